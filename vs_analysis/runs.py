"""results.json's runs as the results documents read them: each run's condition (preset, experiment key,
variant, seed) and figures, the statistics of every condition over its seeds, the commits the runs were made at
and their health, the time a full reproduction would take, and the paper's numbers in the summary's shape.

A condition's statistics are :func:`vs_analysis.statistics.stat` of each of ``COLUMNS`` (mean, sample standard
deviation and 95 % confidence interval, rounded to the digits the documents print, and each run's value). Some
columns are read from figures of the analysis (vs_analysis/metrics.py) that older results lack
(``NOT_YET_ANALYSED``): their claims then say they were not measured. The tracking lag is split into the lags
found inside the cross-correlation's search and the runs whose lag is at the search limit (``LAG_SEARCH_S``: the
correlation still grows there, so the lag is not measured). Session-1 runs (before presets) read as the preset
``NO_PRESET``."""

from __future__ import annotations

import math
from collections.abc import Iterable
from typing import Any

from .statistics import line_fit, stat

#: The source column of the paper's own rows (not the preset ``paper``, which is our run of the paper's method).
PAPER_ROW = "Song & Minami"
#: Label of the runs that predate presets (session 1: the defaults of that time, ideal cameras).
NO_PRESET = "session1"
#: variant -> its label in the tables (in the tables' order)
VARIANT_TEXT = {
    "no_mff": "no MFF",
    "mff": "MFF (Eq. 2-3)",
    "mff_ff": "MFF + J_N, goal/target feed-forward",
    "mff_target": "MFF + J_N, no feed-forward",
    "still": "still camera",
}
E2_KEYS = ("e2_T60", "e2_T40", "e2_T20")
EXPERIMENT_KEYS = ("e1", *E2_KEYS, "e2_still", "e3")

#: the hand error's components (vs_analysis.metrics.COMPONENTS)
HAND_COMPONENTS = ("x", "y", "z", "eps1", "eps2", "eps3")
#: column -> (where in a run's figures, scale, digits); mean and std are stored rounded to these digits.
COLUMNS: dict[str, tuple[tuple[str, ...], float, int]] = {
    "fbar": (("fitness_mean",), 1.0, 4),
    "x": (("hand_error", "rms_whole", "x"), 1.0, 2),
    "y": (("hand_error", "rms_whole", "y"), 1.0, 2),
    "z": (("hand_error", "rms_whole", "z"), 1.0, 2),
    "eps1": (("hand_error", "rms_whole", "eps1"), 1.0, 5),
    "eps2": (("hand_error", "rms_whole", "eps2"), 1.0, 5),
    "eps3": (("hand_error", "rms_whole", "eps3"), 1.0, 5),
    **{f"{c}_moving": (("hand_error", "rms_moving", c), 1.0, 2 if c in "xyz" else 5) for c in HAND_COMPONENTS},
    "settling_position_s": (("settling", "position_s"), 1.0, 2),
    "settling_orientation_s": (("settling", "orientation_s"), 1.0, 2),
    "overshoot_mm": (("hand_error", "overshoot_position_mm"), 1.0, 2),
    "band_exits": (("hand_error", "oscillation", "band_exits"), 1.0, 1),
    "oscillation_s": (("hand_error", "oscillation", "duration_s"), 1.0, 2),
    "oscillation_mm": (("hand_error", "oscillation", "amplitude_mm"), 1.0, 2),
    "fbar_steady": (("fitness_mean_steady",), 1.0, 4),
    "lag_x_s": (("tracking_lag_s", "x"), 1.0, 2),
    "lag_x_valid_s": (("tracking_lag_s", "x"), 1.0, 2),
    "lag_x_at_limit": (("tracking_lag_s", "x"), 1.0, 2),
    "lag_eps2_s": (("tracking_lag_s", "eps2"), 1.0, 2),
    "lag_eps2_valid_s": (("tracking_lag_s", "eps2"), 1.0, 2),
    "lag_eps2_at_limit": (("tracking_lag_s", "eps2"), 1.0, 2),
    "rec_lag_x_s": (("recognition", "lag_s", "x"), 1.0, 2),  # the recognition's lag behind the truth (E3)
    "invalid_pct": (("estimates", "invalid_fraction"), 100.0, 1),
    "frames_without_estimate": (("recording", "frames_without_estimate"), 1.0, 1),
    "frames_without_command": (("recording", "frames_without_command"), 1.0, 1),
    "recorder_lost": (("recording", "lost_total"), 1.0, 1),
    "rtf": (("timing", "real_time_factor"), 1.0, 2),
    "wall_s": (("wall_s",), 1.0, 0),
}
#: the figures the claims read that results analysed before vs_analysis/metrics.py computed them lack -> what each is
NOT_YET_ANALYSED = {
    "band_exits": "hand_error.oscillation.band_exits (how often the position error leaves the settling band after "
    "first entering it)",
    "oscillation_s": "hand_error.oscillation.duration_s (first entry into the settling band to the last return "
    "into it)",
    "oscillation_mm": "hand_error.oscillation.amplitude_mm (the largest position error after the first entry)",
    "fbar_steady": "fitness_mean_steady (F̄ over the steady window, the second half of the run, after acquisition)",
    **{
        f"{c}_moving": f"hand_error.rms_moving.{c} (the RMS error while the desired pose moves: E3's turn)"
        for c in HAND_COMPONENTS
    },
}
#: metrics.tracking_lag's search: lags 0 to this [s], in frames (tests/unit/test_results_claims.py pins it)
LAG_SEARCH_S = 3.0
#: the lag columns: column -> (the lag figure's component, whether the column is the at-limit flag)
LAG_COLUMNS = {
    "lag_x_valid_s": ("x", False),
    "lag_x_at_limit": ("x", True),
    "lag_eps2_valid_s": ("eps2", False),
    "lag_eps2_at_limit": ("eps2", True),
}
#: fallbacks for runs analysed before a figure moved (session 1)
FALLBACK = {
    "invalid_pct": ("recognition", "invalid_fraction"),
    "frames_without_estimate": ("timing", "image_to_pose_missing_frames"),
    "frames_without_command": ("timing", "image_to_command_missing_frames"),
    # runs analysed before the moving window (their E3 started 10 mm from its goal: the whole run is the turn)
    **{f"{c}_moving": ("hand_error", "rms_whole", c) for c in HAND_COMPONENTS},
}


def get(d: Any, path: Iterable[str]) -> Any:
    """The value at ``path`` in nested dicts, None where a part is missing."""
    for p in path:
        if not isinstance(d, dict) or p not in d:
            return None
        d = d[p]
    return d


def figure_at(fig: dict[str, Any], path: str) -> float | None:
    """``fig`` at a dotted ``path`` (``hand_error.rms_whole.x``) as a finite number, None where it is not one."""
    v = get(fig, path.split("."))
    return float(v) if isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) else None


def normalise_run(r: dict[str, Any]) -> dict[str, Any]:
    """A run as the report reads it: preset, key, variant, seed, commit, dirty flag, exit code (None: not
    recorded), attempts and the failed attempts before the one kept (results.json files written before the retry
    existed have neither: one attempt, none failed). Session-1 runs have no preset and a boolean mff."""
    commit = str(get(r, ("run", "git_commit")) or r.get("git_commit") or "unknown")
    variant = r.get("variant") or ("mff" if r.get("mff") in (True, "hand", "on", "true") else "no_mff")
    return {
        "name": r.get("name") or f"{r.get('preset') or NO_PRESET}/{r['key']}-{variant}-seed{r['seed']}",
        "preset": r.get("preset") or NO_PRESET,
        "key": r["key"],
        "variant": variant,
        "seed": int(r["seed"]),
        "commit": commit.removesuffix("-dirty"),
        "dirty": commit.endswith("-dirty"),
        "duration_s": float(get(r, ("run", "duration")) or get(r, ("timing", "sim_duration_s")) or 0.0),
        "exit_code": r.get("exit_code"),
        "attempts": int(r.get("attempts") or 1),
        "failed_attempts": list(r.get("failed_attempts") or []),
        "figures": r,
    }


def frame_period_s(fig: dict[str, Any]) -> float | None:
    """The camera's frame period of a run [s]: its simulated duration over its frames (None: not recorded)."""
    for dur, frames in (
        (get(fig, ("timing", "sim_duration_s")), get(fig, ("timing", "frames"))),
        (get(fig, ("run", "duration")), get(fig, ("estimates", "frames"))),
    ):
        try:
            if dur is not None and frames:
                return float(dur) / float(frames)
        except (TypeError, ValueError):
            continue
    return None


def lag_at_limit(lag: float, period_s: float | None) -> bool:
    """Whether a lag is the last one metrics.tracking_lag searches (within half a frame below LAG_SEARCH_S less
    one frame; without the frame period, within 2 % of LAG_SEARCH_S): the correlation peaks at the boundary."""
    if period_s is None:
        return lag >= 0.98 * LAG_SEARCH_S
    return lag >= LAG_SEARCH_S - 1.5 * period_s


def column_value(fig: dict[str, Any], col: str) -> float | None:
    path, scale, _ = COLUMNS[col]
    if col in LAG_COLUMNS:
        lag = get(fig, path)
        if not isinstance(lag, (int, float)) or isinstance(lag, bool):
            return None
        hit = lag_at_limit(float(lag), frame_period_s(fig))
        return (1.0 if hit else 0.0) if LAG_COLUMNS[col][1] else (None if hit else float(lag))
    v = get(fig, path)
    if v is None and col in FALLBACK:
        v = get(fig, FALLBACK[col])
    return None if not isinstance(v, (int, float)) or isinstance(v, bool) else float(v) * scale


def summarise(runs: list[dict[str, Any]]) -> dict[str, Any]:
    """preset -> key -> variant -> column -> stat, plus the runs, commits and dirty flag of each condition."""
    groups: dict[tuple[str, str, str], list[dict[str, Any]]] = {}
    for r in runs:
        groups.setdefault((r["preset"], r["key"], r["variant"]), []).append(r)
    out: dict[str, Any] = {}
    order = {v: i for i, v in enumerate(VARIANT_TEXT)}
    for (preset, key, variant), unsorted in sorted(
        groups.items(), key=lambda kv: (kv[0][0], kv[0][1], order.get(kv[0][2], 9))
    ):
        rs = sorted(unsorted, key=lambda r: r["seed"])  # each stat's values in the order of the runs
        cell: dict[str, Any] = {
            col: stat([column_value(r["figures"], col) for r in rs], COLUMNS[col][2]) for col in COLUMNS
        }
        cell["seeds"] = sorted(r["seed"] for r in rs)
        cell["duration_s"] = max(r["duration_s"] for r in rs) or None
        cell["runs"] = [r["name"] for r in rs]
        cell["dirty"] = any(r["dirty"] for r in rs)
        cell["commits"] = sorted({r["commit"][:10] for r in rs})
        out.setdefault(preset, {}).setdefault(key, {})[variant] = cell
    return out


def presets(summary: dict[str, Any]) -> list[str]:
    """The presets of a summary in the documents' order: paper, suite, the session-1 runs, then the others."""
    order = ["paper", "suite", NO_PRESET]
    return [p for p in order if p in summary] + sorted(p for p in summary if p not in order)


def paper_numbers() -> dict[str, Any]:
    """The paper's figures (vs_interfaces.paper) in the shape of the summary's cells."""
    from vs_interfaces import paper

    names = ("fbar", "x", "y", "z", "eps1", "eps2", "eps3")
    table3: dict[str, dict[str, dict[str, float]]] = {}
    for (T, mff), vals in sorted(paper.TABLE3.items(), key=lambda kv: (-kv[0][0], kv[0][1])):
        table3.setdefault(f"e2_T{T}", {})["mff" if mff else "no_mff"] = dict(zip(names, vals, strict=True))
    return {
        "table3": table3,
        "e1_settling_s": dict(paper.E1_SETTLING_S),
        "e1_text": paper.E1_PAPER_TEXT,
        "periods_s": [int(p) for p in paper.E2_PERIODS_S],
        "still_fbar": paper.STILL_FBAR,
    }


# --- provenance of the whole set ---------------------------------------------------------------------------
def commits(runs: list[dict[str, Any]]) -> dict[str, Any]:
    by: dict[str, dict[str, int]] = {}
    for r in runs:
        d = by.setdefault(r["commit"], {"runs": 0, "dirty": 0})
        d["runs"] += 1
        d["dirty"] += int(r["dirty"])
    return {
        "distinct": len(by),
        "runs": len(runs),
        "dirty_runs": sum(d["dirty"] for d in by.values()),
        "one_clean_commit": len(by) == 1 and not any(d["dirty"] for d in by.values()),
        "by_commit": {k[:10]: v for k, v in sorted(by.items(), key=lambda kv: -kv[1]["runs"])},
    }


def odd_runs(runs: list[dict[str, Any]], expected: str) -> list[str]:
    """Names of the runs whose recorded commit (``sha`` or ``sha-dirty``) is not ``expected``."""
    return [r["name"] for r in runs if r["commit"] + ("-dirty" if r["dirty"] else "") != expected]


def run_health(results: dict[str, Any]) -> dict[str, Any]:
    """What the header says about the runs themselves: the commit the reproduction started at and the runs that
    recorded another, the runs that failed (non-zero exit code) or have none recorded, and the retried ones."""
    runs = [normalise_run(r) for r in results["runs"]]
    expected = results.get("expected_commit")
    return {
        "expected": expected,
        "odd": odd_runs(runs, expected) if expected else None,
        "failed": [(r["name"], r["exit_code"]) for r in runs if r["exit_code"] not in (0, None)],
        "no_exit_code": [r["name"] for r in runs if r["exit_code"] is None],
        "retried": [(r["name"], r["attempts"], r["failed_attempts"]) for r in runs if r["attempts"] > 1],
        "runs": len(runs),
    }


def timing_estimate(runs: list[dict[str, Any]], plan: dict[str, Any] | None, jobs: int) -> dict[str, Any]:
    """How long the full reproduction (``plan``: its number of runs and simulated seconds) would take, from these
    runs: a least-squares line wall = a + b * simulated seconds over the runs (a = start-up and analysis per run),
    at the ``jobs`` they ran with. An estimate, labelled so; the real run's measured total replaces it."""
    pts = [(r["duration_s"], w) for r in runs if (w := column_value(r["figures"], "wall_s")) and r["duration_s"] > 0]
    out: dict[str, Any] = {"jobs": jobs, "runs_fitted": len(pts)}
    if plan is None or len({d for d, _ in pts}) < 2:
        return out | {"estimate_min": None}
    a, b = line_fit(pts)
    return out | {
        "startup_s": round(a, 1),
        "wall_per_sim_s": round(b, 2),
        "plan_runs": plan["runs"],
        "plan_sim_s": plan["sim_s"],
        "estimate_min": round((plan["runs"] * a + b * plan["sim_s"]) / 60.0 / jobs),
    }
