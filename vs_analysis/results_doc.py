"""docs/RESULTS.md from docs/results/results.json: every number in the document is a value of that file.

``vs-run --reproduce`` writes the runs' figures into results.json; :func:`complete` adds, by code, the paper's
numbers (``vs_interfaces.paper``), the statistics over the seeds of every condition (:func:`summarise`, mean and
sample standard deviation, rounded to the digits the document prints) and the claims table (:func:`claims`).
:func:`render` then writes the tables and fills the hand-written discussion (docs/RESULTS.template.md) whose
numbers are placeholders ``{{path.into.results:fmt}}``; ``{{P.…}}`` inside a ``<!-- per-preset -->`` block is
repeated for every preset. tests/unit/test_results_doc.py checks that RESULTS.md is what this module builds
from results.json, that it states no number results.json does not contain, and that README's results table is
RESULTS.md's. No rclpy: a pure module (matplotlib only in :mod:`vs_analysis.results_plots`).

Claims (thresholds, also printed under the claims table): two conditions differ when their means differ by
more than ``RESOLVE_SE`` standard errors of the difference (one seed: by the sign alone, marked); "flat" means
F̄ varies by at most ``FLAT_FBAR`` over the three periods and the x RMS by at most a factor ``FLAT_X_RATIO``;
"F̄ matches the still camera" means within ``STILL_FBAR`` of the still-camera run's F̄ at every period. A run
that never settled has no settling time: MFF "settles faster" only when its runs settle (none settling in either
variant: does not hold). The paper preset's recognition cause (``PAPER_GA_CAUSE``) is attached only where every
condition a claim compares had at least ``GA_FAILS_INVALID_PCT`` % invalid estimates.

A subset of the reproduction (``vs-run --reproduce --only e2``) renders too: a placeholder naming a preset,
experiment or variant these results do not have reads "n/a"; any other unknown name is an error.
"""

from __future__ import annotations

import json
import math
import re
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any

from vs_interfaces.provenance import repo_relative

from .metrics import ORIENTATION_BAND, POSITION_BAND_M

REPO = Path(__file__).resolve().parent.parent
DOCS = REPO / "docs"
RESULTS_JSON = DOCS / "results" / "results.json"
RESULTS_MD = DOCS / "RESULTS.md"
TEMPLATE = DOCS / "RESULTS.template.md"
DEVIATIONS_MD = DOCS / "DEVIATIONS.md"
DEVIATIONS_TEMPLATE = DOCS / "DEVIATIONS.template.md"
DEVIATIONS_JSON = REPO / "benchmarks" / "results" / "deviations.json"
README = REPO / "README.md"
BLOCK = "results"  # <!-- results:begin --> ... <!-- results:end --> in RESULTS.md and README.md

RESOLVE_SE = 2.0
FLAT_FBAR = 0.01
FLAT_X_RATIO = 1.25
STILL_FBAR = 0.01
MIN_SEEDS = 3  # conditions with fewer seeds are marked (n=…)
#: PAPER_GA_CAUSE (the paper GA does not find the marker) is named only when every condition a claim compares had
#: at least this mean percentage of frames without a valid estimate; below it the cause is "not yet isolated".
GA_FAILS_INVALID_PCT = 20.0
#: what a placeholder of a preset, experiment or variant absent from these results (a subset) reads
NA = "n/a"
#: the settling band of vs_analysis.metrics, as the document prints it
SETTLING_BAND = {"position_mm": round(POSITION_BAND_M * 1000, 6), "eps": ORIENTATION_BAND}

#: The source column of the paper's own rows (not the preset ``paper``, which is our run of the paper's method).
PAPER_ROW = "Song & Minami"
#: Label of the runs that predate presets (session 1: the defaults of that time, ideal cameras).
NO_PRESET = "session1"
PRESET_TEXT = {
    "paper": "the paper's method: its 1-Step GA, the servo uses every estimate, no feed-forward, realistic cameras",
    "suite": "the suite's method: its GA, the servo holds on an invalid estimate, realistic cameras",
    "paper_start": "the paper's method with its GA's first population round the experiment's stated start pose "
    "(an isolating experiment: the paper's GA acquires from a start near the marker's pose, rarely from the whole "
    "search box)",
    NO_PRESET: "no preset (session-1 runs: the suite's GA and servo defaults of that time, ideal cameras)",
}
VARIANT_TEXT = {
    "no_mff": "no MFF",
    "mff": "MFF (Eq. 2-3)",
    "mff_ff": "MFF + J_N, goal/target feed-forward",
    "still": "still camera",
}
E2_KEYS = ("e2_T60", "e2_T40", "e2_T20")
EXPERIMENT_KEYS = ("e1", *E2_KEYS, "e2_still", "e3")

#: column -> (where in a run's figures, scale, digits); mean and std are stored rounded to these digits.
COLUMNS: dict[str, tuple[tuple[str, ...], float, int]] = {
    "fbar": (("fitness_mean",), 1.0, 4),
    "x": (("hand_error", "rms_whole", "x"), 1.0, 2),
    "y": (("hand_error", "rms_whole", "y"), 1.0, 2),
    "z": (("hand_error", "rms_whole", "z"), 1.0, 2),
    "eps1": (("hand_error", "rms_whole", "eps1"), 1.0, 4),
    "eps2": (("hand_error", "rms_whole", "eps2"), 1.0, 4),
    "eps3": (("hand_error", "rms_whole", "eps3"), 1.0, 4),
    "settling_position_s": (("settling", "position_s"), 1.0, 2),
    "settling_orientation_s": (("settling", "orientation_s"), 1.0, 2),
    "overshoot_mm": (("hand_error", "overshoot_position_mm"), 1.0, 2),
    "lag_x_s": (("tracking_lag_s", "x"), 1.0, 2),
    "lag_eps2_s": (("tracking_lag_s", "eps2"), 1.0, 2),
    "invalid_pct": (("estimates", "invalid_fraction"), 100.0, 1),
    "frames_without_estimate": (("recording", "frames_without_estimate"), 1.0, 1),
    "frames_without_command": (("recording", "frames_without_command"), 1.0, 1),
    "recorder_lost": (("recording", "lost_total"), 1.0, 1),
    "rtf": (("timing", "real_time_factor"), 1.0, 2),
    "wall_s": (("wall_s",), 1.0, 0),
}
#: fallbacks for runs analysed before a figure moved (session 1)
FALLBACK = {
    "invalid_pct": ("recognition", "invalid_fraction"),
    "frames_without_estimate": ("timing", "image_to_pose_missing_frames"),
    "frames_without_command": ("timing", "image_to_command_missing_frames"),
}


# --- the data ----------------------------------------------------------------------------------------------
def _get(d: Any, path: Iterable[str]) -> Any:
    for p in path:
        if not isinstance(d, dict) or p not in d:
            return None
        d = d[p]
    return d


def normalise_run(r: dict[str, Any]) -> dict[str, Any]:
    """A run as the report reads it: preset, key, variant, seed, commit, dirty flag, exit code (None: not
    recorded), attempts and the failed attempts before the one kept (results.json files written before the retry
    existed have neither: one attempt, none failed). Session-1 runs have no preset and a boolean mff."""
    commit = str(_get(r, ("run", "git_commit")) or r.get("git_commit") or "unknown")
    variant = r.get("variant") or ("mff" if r.get("mff") in (True, "hand", "on", "true") else "no_mff")
    return {
        "name": r.get("name") or f"{r.get('preset') or NO_PRESET}/{r['key']}-{variant}-seed{r['seed']}",
        "preset": r.get("preset") or NO_PRESET,
        "key": r["key"],
        "variant": variant,
        "seed": int(r["seed"]),
        "commit": commit.removesuffix("-dirty"),
        "dirty": commit.endswith("-dirty"),
        "duration_s": float(_get(r, ("run", "duration")) or _get(r, ("timing", "sim_duration_s")) or 0.0),
        "exit_code": r.get("exit_code"),
        "attempts": int(r.get("attempts") or 1),
        "failed_attempts": list(r.get("failed_attempts") or []),
        "figures": r,
    }


def column_value(fig: dict[str, Any], col: str) -> float | None:
    path, scale, _ = COLUMNS[col]
    v = _get(fig, path)
    if v is None and col in FALLBACK:
        v = _get(fig, FALLBACK[col])
    return None if not isinstance(v, (int, float)) or isinstance(v, bool) else float(v) * scale


def stat(values: list[float | None], digits: int) -> dict[str, Any]:
    """n, mean and sample standard deviation (ddof 1; None for one value) rounded to ``digits``; ``missing``
    counts the runs without the figure (e.g. never settled)."""
    v = [x for x in values if x is not None and math.isfinite(x)]
    out: dict[str, Any] = {"n": len(v), "missing": len(values) - len(v)}
    if not v:
        return out | {"mean": None, "std": None}
    mean = sum(v) / len(v)
    std = math.sqrt(sum((x - mean) ** 2 for x in v) / (len(v) - 1)) if len(v) > 1 else None
    return out | {"mean": round(mean, digits), "std": None if std is None else round(std, digits)}


def summarise(runs: list[dict[str, Any]]) -> dict[str, Any]:
    """preset -> key -> variant -> column -> stat, plus the runs, commits and dirty flag of each condition."""
    groups: dict[tuple[str, str, str], list[dict[str, Any]]] = {}
    for r in runs:
        groups.setdefault((r["preset"], r["key"], r["variant"]), []).append(r)
    out: dict[str, Any] = {}
    order = {v: i for i, v in enumerate(VARIANT_TEXT)}
    for (preset, key, variant), rs in sorted(
        groups.items(), key=lambda kv: (kv[0][0], kv[0][1], order.get(kv[0][2], 9))
    ):
        cell: dict[str, Any] = {
            col: stat([column_value(r["figures"], col) for r in rs], COLUMNS[col][2]) for col in COLUMNS
        }
        cell["seeds"] = sorted(r["seed"] for r in rs)
        cell["runs"] = [r["name"] for r in sorted(rs, key=lambda r: r["seed"])]
        cell["dirty"] = any(r["dirty"] for r in rs)
        cell["commits"] = sorted({r["commit"][:10] for r in rs})
        out.setdefault(preset, {}).setdefault(key, {})[variant] = cell
    return out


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


# --- claims ------------------------------------------------------------------------------------------------
def _num(st: dict[str, Any] | None) -> str:
    if not st or st.get("mean") is None:
        return "—"
    return f"{st['mean']}" + (f" ± {st['std']}" if st.get("std") is not None else "")


def less(a: dict[str, Any] | None, b: dict[str, Any] | None) -> str:
    """'less' / 'greater' / 'within spread' / 'missing' for the means of two stats (a against b)."""
    if not a or not b or a.get("mean") is None or b.get("mean") is None:
        return "missing"
    d = a["mean"] - b["mean"]
    if a["n"] < 2 or b["n"] < 2:
        return "less" if d < 0 else ("greater" if d > 0 else "within spread")
    se = math.sqrt(a["std"] ** 2 / a["n"] + b["std"] ** 2 / b["n"])
    if abs(d) <= RESOLVE_SE * se:
        return "within spread"
    return "less" if d < 0 else "greater"


#: Where a claim does not hold: the isolating experiment that found why (a benchmark JSON), by claim and preset
#: ("*": every preset). Text without numbers: the numbers are in the cited JSON. The feed-forward benchmark ran
#: the suite's GA, so its causes are the suite preset's; the paper preset's failures have their own.
CAUSES: dict[str, dict[str, tuple[str, str | None]]] = {
    "e3_lags_less": {
        "suite": (
            "MFF as printed (Eq. 2) predicts only the image motion the hand causes; on a moving target it removes "
            "the part of the apparent motion that was cancelling the target's own. Adding the target's motion "
            "(the J_N term of Eq. 1, mff hand_target) removes the lag: isolated by the feed-forward benchmark "
            "(hand/none against hand_target rows of E3).",
            "benchmarks/results/bench_feedforward.json",
        )
    },
    "e2_mff_flat": {
        "suite": (
            "The RMS x error with MFF grows as T shrinks because it is the controller's lag behind the moving goal "
            "(Eq. 10-11 have no feed-forward of the goal's rate), not the recogniser's: the servo's goal "
            "feed-forward (feedforward goal) removes it, isolated by the feed-forward benchmark (E2 rows).",
            "benchmarks/results/bench_feedforward.json",
        )
    },
    "e3_other_axes_less": {
        "suite": (
            "The same cause as the lag: with the hand-only prediction the hand follows the turning target later, "
            "so the sideways axes deviate more; the feed-forward benchmark isolates it (E3 rows).",
            "benchmarks/results/bench_feedforward.json",
        )
    },
}
#: The paper preset's cause for every claim that does not hold: its recognition, isolated without servo or motion
PAPER_GA_CAUSE = (
    "The paper preset's plain 1-Step GA does not find the marker from its random start, so the recognition fails, "
    "not the controller. Isolated on still E1 stereo pairs without servo or motion (the fresh-GA benchmark), one "
    "change at a time: from a random population over the whole search box the paper's operators (selection, "
    "crossover, Gaussian mutation, elitism; only the fitness reads the images) stall in partial matches, one or two "
    "balls matched and the rest off, and neither a weaker selection nor a mutation of about one gene at a time "
    "frees them. With only its first population drawn round the true pose (the whole search box kept, as the "
    "preset paper_start does with the stated start pose) the same GA acquires in most starts, and the wider that "
    "first population the more it stalls. The paper starts every experiment from a stated pose and does not say "
    "how its population was initialised; the reproduction's paper preset starts from a random population (a "
    "deviation, DEVIATIONS.md). The suite's GA acquires from the whole box through its search aids that read the "
    "images beyond the fitness (the coarse guide above all: benchmarks/results/bench_fresh_ga_isolate.json).",
    "benchmarks/results/bench_fresh_ga_start.json",
)
#: the configurations of PAPER_GA_CAUSE's benchmark quoted with their counts (each must be in it), and what each is
FRESH_GA_QUOTED = {
    "paper": "from a random population over the whole box",
    "paper_start_near": "first population round the true pose",
    "paper_start_near2": "round it, {f} times as wide",
    "paper_start_near4": "round it, {f} times as wide",
    "paper_box_near": "searching only the box round the true pose",
    "paper_low_pressure": "a weaker selection",
    "paper_one_gene": "one gene per mutation",
}


def fresh_ga_counts(path: Path | None = None) -> str:
    """The acquisitions PAPER_GA_CAUSE rests on, read from its benchmark: for each quoted configuration the runs
    valid within the horizon, and the half widths of the first population round the true pose."""
    doc = json.loads((path or REPO / PAPER_GA_CAUSE[1]).read_text())
    fig, summary = doc["figures"], doc["figures"]["summary"]
    missing = [c for c in FRESH_GA_QUOTED if c not in summary]
    if missing:
        raise KeyError(f"{path or PAPER_GA_CAUSE[1]} has no runs of {', '.join(missing)}")
    near = fig["configs"]["paper_start_near"]["start_around_truth"]

    def what(c: str) -> str:
        half = (fig["configs"][c].get("start_around_truth") or near)[0]
        return FRESH_GA_QUOTED[c].format(f=f"{half / near[0]:g}")

    parts = [f"{what(c)}: {summary[c]['valid_within_horizon']} of {summary[c]['runs']}" for c in FRESH_GA_QUOTED]
    return (
        f"Runs of the paper's GA valid within {fig['generations']} generations: {'; '.join(parts)} (round the true "
        f"pose: ± {near[0] * 1e3:g} mm in x and y, ± {near[2] * 1e3:g} mm in z, ± {near[3]:g} in each quaternion "
        "component)."
    )


NOT_ISOLATED = "cause not yet isolated"
NOT_APPLICABLE = "not applicable"
NOT_MEASURED = "no run of these results has the figure (analysed before the figure existed)"
NOT_RUN = "these results have no run of this condition (a subset of the reproduction)"


def _invalid_range(cells: dict[str, Any], compared: Iterable[tuple[str, str]]) -> tuple[float, float] | None:
    """(lowest, highest) mean invalid-estimate percentage over the compared (key, variant) conditions; None when
    one of them lacks the figure."""
    vals = [_get(cells, (k, v, "invalid_pct", "mean")) for k, v in compared]
    if not vals or any(x is None for x in vals):
        return None
    return min(vals), max(vals)


def _paper_cause(cells: dict[str, Any], compared: tuple[tuple[str, str], ...]) -> tuple[str, str | None]:
    """PAPER_GA_CAUSE with the measured invalid-estimate share it rests on, when that share is high (at least
    GA_FAILS_INVALID_PCT in every compared condition); otherwise "not yet isolated" with the measured share."""
    got = _invalid_range(cells, compared)
    if got is None:
        return NOT_ISOLATED, None
    lo, hi = got
    share = f"{lo} %" if lo == hi else f"{lo} to {hi} %"
    if lo >= GA_FAILS_INVALID_PCT:
        return (
            f"{PAPER_GA_CAUSE[0]} {fresh_ga_counts()} Measured here: {share} of the frames of the compared conditions "
            f"had no valid estimate (this cause is named at {GA_FAILS_INVALID_PCT} % or more).",
            PAPER_GA_CAUSE[1],
        )
    return (
        f"{NOT_ISOLATED} (invalid estimates in {share} of the frames, below the {GA_FAILS_INVALID_PCT} % at which "
        "the paper GA's failure to find the marker is named as the cause)",
        None,
    )


def _claim(
    text: str,
    verdict: str,
    figure: str,
    threshold: str,
    claim_id: str,
    preset: str,
    plot: str | None,
    *,
    cells: dict[str, Any] | None = None,
    compared: tuple[tuple[str, str], ...] = (),
    not_run: bool = False,
) -> dict[str, Any]:
    """One claim's row; where it does not hold, the cause: the isolating experiment of ``CAUSES``, else (preset
    ``paper``) ``PAPER_GA_CAUSE`` gated on the ``compared`` conditions' invalid estimates, else not isolated."""
    out = {"claim": text, "verdict": verdict, "figure": figure, "threshold": threshold, "plot": plot}
    if verdict.startswith("holds"):
        return out
    specific = CAUSES.get(claim_id, {}).get(preset) or CAUSES.get(claim_id, {}).get("*")
    cause: str
    evidence: str | None
    if verdict.startswith("not measured"):
        cause, evidence = (NOT_RUN if not_run else NOT_MEASURED), None
    elif specific:
        cause, evidence = specific
    elif preset == "paper":
        cause, evidence = _paper_cause(cells or {}, compared)
    elif preset.startswith("paper") and (got := _invalid_range(cells or {}, compared)) is not None:
        share = f"{got[0]} %" if got[0] == got[1] else f"{got[0]} to {got[1]} %"
        cause, evidence = (
            f"{NOT_ISOLATED} (invalid estimates in {share} of the frames of the compared conditions)",
            None,
        )
    else:
        cause, evidence = NOT_ISOLATED, None
    return out | {"cause": cause, "evidence": evidence}


def _verdict(parts: list[str], one_seed: bool) -> str:
    if "missing" in parts:
        return "not measured"
    if all(p == "less" for p in parts):
        return "holds" + (" (one seed)" if one_seed else "")
    if any(p == "greater" for p in parts):
        return "does not hold"
    return "not resolved (within the spread over seeds)"


#: The claims that compare MFF with no MFF on one experiment: id -> (claim, experiment, [(column, label, unit)],
#: threshold text, plot). Each holds when every column is lower with MFF, resolved (``less``).
PAIR_CLAIMS: dict[str, tuple[str, str, tuple[tuple[str, str, str], ...], str, str]] = {
    "e1_settles_faster": (
        "E1: with MFF the hand settles faster (position and orientation)",
        "e1",
        (("settling_position_s", "settling position", "s"), ("settling_orientation_s", "settling orientation", "s")),
        "both settling times lower with MFF, resolved",
        "results/e1_hand_pose.png",
    ),
    "e1_oscillates_less": (
        "E1: with MFF the hand oscillates less",
        "e1",
        (("overshoot_mm", "overshoot past the goal (largest position component)", "mm"),),
        "overshoot lower with MFF, resolved",
        "results/e1_hand_pose.png",
    ),
    "e3_lags_less": (
        "E3: with MFF the hand lags less behind the turning target",
        "e3",
        (("lag_x_s", "lag of the hand (x, the sideways swing)", "s"),),
        "lag lower with MFF, resolved",
        "results/e3_turn.png",
    ),
    "e3_other_axes_less": (
        "E3: with MFF the other axes deviate less",
        "e3",
        (("y", "RMS y", "mm"), ("z", "RMS z", "mm"), ("eps1", "RMS ε1", ""), ("eps3", "RMS ε3", "")),
        "every one of y, z, ε1, ε3 lower with MFF, resolved",
        "results/e3_turn.png",
    ),
}


def _pair_claim(
    cells: dict[str, Any],
    preset: str,
    one: bool,
    claim_id: str,
    text: str,
    key: str,
    cols: tuple[tuple[str, str, str], ...],
    threshold: str,
    plot: str,
) -> dict[str, Any]:
    on, off = cells.get(key, {}).get("mff", {}), cells.get(key, {}).get("no_mff", {})
    compared = ((key, "mff"), (key, "no_mff"))
    if not on or not off:
        return _claim(
            text,
            "not measured",
            f"no {key} runs with and without MFF in these results",
            threshold,
            claim_id,
            preset,
            plot,
            not_run=True,
        )
    parts, figures = [], []
    for col, label, unit in cols:
        a, b = on.get(col), off.get(col)
        if col.startswith("settling_"):
            parts.append(settles_less(a, b))
            figures.append(_settling_figure(label, a, b))
        else:
            parts.append(less(a, b))
            figures.append(f"{label} {_num(a)} {unit} with MFF against {_num(b)} {unit} without".replace("  ", " "))
    return _claim(
        text,
        _verdict(parts, one),
        "; ".join(figures),
        threshold,
        claim_id,
        preset,
        plot,
        cells=cells,
        compared=compared,
    )


def _runs(st: dict[str, Any] | None) -> int:
    return 0 if not st else int(st.get("n", 0)) + int(st.get("missing", 0))


def settles_less(on: dict[str, Any] | None, off: dict[str, Any] | None) -> str:
    """:func:`less` for settling times, where a run that never settled has no figure (the stat's ``missing``):
    with MFF never settling it cannot settle faster ('greater', also when neither settles); every MFF run settled
    and none without: 'less'; both settled in every run: the means compared; otherwise 'within spread'."""
    if not _runs(on) or not _runs(off):
        return "missing"
    assert on is not None and off is not None
    if not on["missing"] and not off["missing"]:
        return less(on, off)
    if on["n"] == 0:
        return "greater"
    if off["n"] == 0 and not on["missing"]:
        return "less"
    return "within spread"


def _settling_figure(label: str, on: dict[str, Any] | None, off: dict[str, Any] | None) -> str:
    if _runs(on) and _runs(off) and on and off and not on["missing"] and not off["missing"]:
        return f"{label} {_num(on)} s with MFF against {_num(off)} s without"

    def part(st: dict[str, Any] | None, what: str) -> str:
        n = 0 if not st else st.get("n", 0)
        return f"{n} of {_runs(st)}{what}" + (f" ({_num(st)} s)" if n else "")

    return f"{label}: settled in {part(on, ' runs with MFF')}, {part(off, ' without')}"


def claims_for(cells: dict[str, Any], preset: str, still: dict[str, Any] | None = None) -> dict[str, Any]:
    """The paper's claims, judged on one preset's summary (``cells``: key -> variant -> column -> stat)."""

    def c(key: str, variant: str, col: str) -> Any:  # a stat dict[str, Any] or None
        return _get(cells, (key, variant, col))

    one = any(_get(cells, (k, v, "fbar", "n")) == 1 for k in cells for v in cells[k])
    out: dict[str, dict[str, Any]] = {
        k: _pair_claim(cells, preset, one, k, *spec) for k, spec in PAIR_CLAIMS.items() if k[:2] == "e1"
    }
    # E2
    f_no = [c(k, "no_mff", "fbar") for k in E2_KEYS]
    x_no = [c(k, "no_mff", "x") for k in E2_KEYS]
    no_run = {v: not all(_get(cells, (k, v)) for k in E2_KEYS) for v in ("no_mff", "mff")}
    if any(s is None or s.get("mean") is None for s in f_no + x_no):
        verdict = "not measured"
    else:
        parts = [less(f_no[2], f_no[0]), less(x_no[0], x_no[2])]
        mono = (
            f_no[0]["mean"] > f_no[1]["mean"] > f_no[2]["mean"] and x_no[0]["mean"] < x_no[1]["mean"] < x_no[2]["mean"]
        )
        verdict = _verdict(parts, one) if mono or "greater" in parts else "does not hold"
    out["e2_no_mff_degrades"] = _claim(
        "E2: without MFF F̄ falls and the errors grow as T shrinks",
        verdict,
        "no E2 runs without MFF at every period in these results"
        if no_run["no_mff"]
        else "no MFF, T = 60 / 40 / 20 s: F̄ "
        + " / ".join(_num(s) for s in f_no)
        + "; RMS x "
        + " / ".join(_num(s) for s in x_no)
        + " mm",
        "F̄ decreasing and RMS x (the axis the goal moves along) increasing from T = 60 to 20 s, "
        "the end points resolved",
        "e2_no_mff_degrades",
        preset,
        "results/e2_table3.png",
        cells=cells,
        compared=tuple((k, "no_mff") for k in E2_KEYS),
        not_run=no_run["no_mff"],
    )
    f_on = [c(k, "mff", "fbar") for k in E2_KEYS]
    x_on = [c(k, "mff", "x") for k in E2_KEYS]
    if any(s is None or s.get("mean") is None for s in f_on + x_on):
        verdict, fig_text = (
            "not measured",
            "no E2 runs with MFF at every period in these results" if no_run["mff"] else "—",
        )
    else:
        f_range = round(max(s["mean"] for s in f_on) - min(s["mean"] for s in f_on), 4)
        x_ratio = round(max(s["mean"] for s in x_on) / max(min(s["mean"] for s in x_on), 1e-9), 2)
        verdict = "holds" if f_range <= FLAT_FBAR and x_ratio <= FLAT_X_RATIO else "does not hold"
        fig_text = (
            "MFF, T = 60 / 40 / 20 s: F̄ "
            + " / ".join(_num(s) for s in f_on)
            + f" (range {f_range}); RMS x "
            + " / ".join(_num(s) for s in x_on)
            + f" mm (max / min {x_ratio})"
        )
    out["e2_mff_flat"] = _claim(
        "E2: with MFF F̄ and the errors stay flat as T shrinks",
        verdict,
        fig_text,
        f"F̄ range over T at most {FLAT_FBAR}, RMS x max / min at most {FLAT_X_RATIO}",
        "e2_mff_flat",
        preset,
        "results/e2_table3.png",
        cells=cells,
        compared=tuple((k, "mff") for k in E2_KEYS),
        not_run=no_run["mff"],
    )
    if still is None or still.get("mean") is None or any(s is None or s.get("mean") is None for s in f_on):
        verdict = "not measured"
        fig_text = (
            "no still-camera run in these results"
            if not _get(cells, ("e2_still", "still"))
            else "no E2 runs with MFF at every period in these results"
            if no_run["mff"]
            else "—"
        )
    else:
        gaps = [round(abs(s["mean"] - still["mean"]), 4) for s in f_on]
        verdict = "holds" if max(gaps) <= STILL_FBAR else "does not hold"
        fig_text = f"still camera F̄ {_num(still)}; MFF at T = 60 / 40 / 20 s differs by " + " / ".join(map(str, gaps))
    out["e2_mff_matches_still"] = _claim(
        "E2: with MFF F̄ matches the still camera's",
        verdict,
        fig_text,
        f"|F̄(MFF, T) − F̄(still)| at most {STILL_FBAR} at every T",
        "e2_mff_matches_still",
        preset,
        "results/e2_table3.png",
        cells=cells,
        compared=(*((k, "mff") for k in E2_KEYS), ("e2_still", "still")),
        not_run=no_run["mff"] or not _get(cells, ("e2_still", "still")),
    )
    out |= {k: _pair_claim(cells, preset, one, k, *spec) for k, spec in PAIR_CLAIMS.items() if k[:2] == "e3"}
    return out


def paper_claims(paper: dict[str, Any]) -> dict[str, Any]:
    """The same code on the paper's own Table 3 (one 'seed'): the thresholds make the paper's claims hold."""
    t3 = paper["table3"]
    cells = {
        k: {v: {col: {"n": 1, "mean": val, "std": None} for col, val in t3[k][v].items()} for v in t3[k]} for k in t3
    }
    got = claims_for(cells, "paper_table3")
    return {k: got[k]["verdict"] for k in ("e2_no_mff_degrades", "e2_mff_flat")}


def claims(summary: dict[str, Any], experiments: dict[str, list[str]] | None = None) -> dict[str, Any]:
    """Every preset's claims; a claim of an experiment a preset cannot run (``experiments``: preset -> the ones
    it runs, reproduce.PRESET_EXPERIMENTS) is "not applicable" and left out of the count."""
    out = {}
    for preset, cells in summary.items():
        still = _get(cells, ("e2_still", "still", "fbar"))
        out[preset] = claims_for(cells, preset, still)
        allowed = (experiments or {}).get(preset)
        for claim_id, c in out[preset].items():
            if allowed is not None and claim_id.split("_")[0] not in allowed:
                out[preset][claim_id] = {
                    "claim": c["claim"],
                    "verdict": NOT_APPLICABLE,
                    "figure": f"the preset {preset} runs only {', '.join(e.upper() for e in allowed)}",
                    "threshold": c["threshold"],
                    "plot": None,
                }
    return out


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


def timing_estimate(runs: list[dict[str, Any]], plan: dict[str, Any] | None, jobs: int) -> dict[str, Any]:
    """How long the full reproduction (``plan``: its number of runs and simulated seconds) would take, from these
    runs: a least-squares line wall = a + b * simulated seconds over the runs (a = start-up and analysis per run),
    at the ``jobs`` they ran with. An estimate, labelled so; the real run's measured total replaces it."""
    pts = [(r["duration_s"], w) for r in runs if (w := column_value(r["figures"], "wall_s")) and r["duration_s"] > 0]
    out: dict[str, Any] = {"jobs": jobs, "runs_fitted": len(pts)}
    if plan is None or len({d for d, _ in pts}) < 2:
        return out | {"estimate_min": None}
    n = len(pts)
    mx, my = sum(d for d, _ in pts) / n, sum(w for _, w in pts) / n
    b = sum((d - mx) * (w - my) for d, w in pts) / sum((d - mx) ** 2 for d, _ in pts)
    a = my - b * mx
    return out | {
        "startup_s": round(a, 1),
        "wall_per_sim_s": round(b, 2),
        "plan_runs": plan["runs"],
        "plan_sim_s": plan["sim_s"],
        "estimate_min": round((plan["runs"] * a + b * plan["sim_s"]) / 60.0 / jobs),
    }


def complete(results: dict[str, Any]) -> dict[str, Any]:
    """results.json with the derived sections (paper, summary, claims, commits) recomputed from its runs."""
    runs = [normalise_run(r) for r in results["runs"]]
    out = dict(results)
    out.setdefault("jobs", 1)  # session-1 results ran one run at a time
    out["paper"] = paper_numbers()
    out["summary"] = summarise(runs)
    out["claims"] = claims(out["summary"], results.get("preset_experiments"))
    out["paper_claims"] = paper_claims(out["paper"])
    out["commits"] = commits(runs)
    out["preset_text"] = {p: PRESET_TEXT.get(p, p) for p in out["summary"]}
    out["thresholds"] = {
        "resolve_se": RESOLVE_SE,
        "flat_fbar": FLAT_FBAR,
        "flat_x_ratio": FLAT_X_RATIO,
        "still_fbar": STILL_FBAR,
        "ga_fails_invalid_pct": GA_FAILS_INVALID_PCT,
        "min_seeds": MIN_SEEDS,
        "settling_band": SETTLING_BAND,
    }
    out["claims_count"] = {
        p: {
            "holds": sum(c["verdict"].startswith("holds") for c in cl.values()),
            "of": sum(c["verdict"] != NOT_APPLICABLE for c in cl.values()),
        }
        for p, cl in out["claims"].items()
    }
    out["timing_estimate"] = timing_estimate(runs, results.get("plan_full"), int(out["jobs"]))
    out["timing_by_experiment"] = {
        k: stat([column_value(r["figures"], "wall_s") for r in runs if r["key"] == k], 0)
        for k in EXPERIMENT_KEYS
        if any(r["key"] == k for r in runs)
    }
    return out


# --- the document ------------------------------------------------------------------------------------------
PLACEHOLDER = re.compile(r"\{\{\s*([^}:\s]+)\s*(?::([^}]*))?\}\}")
PER_PRESET = re.compile(r"<!-- per-preset -->\n(.*?)<!-- /per-preset -->\n", re.S)


class AbsentFromResults(KeyError):
    """A placeholder names a preset, experiment or variant that these results (a subset) do not have."""


def _schema() -> dict[str, list[set[str]]]:
    """section -> the names each later part of a path into it may have (the shape complete() gives them)."""
    presets = set(PRESET_TEXT) | {"paper", "suite"}
    claim_ids = set(PAIR_CLAIMS) | {"e2_no_mff_degrades", "e2_mff_flat", "e2_mff_matches_still"}
    return {
        "summary": [
            presets,
            set(EXPERIMENT_KEYS),
            set(VARIANT_TEXT),
            set(COLUMNS) | {"seeds", "runs", "dirty", "commits"},
            {"n", "missing", "mean", "std"},
        ],
        "claims": [presets, claim_ids, {"claim", "verdict", "figure", "threshold", "plot", "cause", "evidence"}],
        "claims_count": [presets, {"holds", "of"}],
        "preset_text": [presets],
        "errors_vs_paper": [presets],
    }


def _absent_may_be(parts: list[str], i: int) -> bool:
    """Whether part ``i`` of a placeholder's path is a name of the reproduction's plan that a subset may lack
    (a known preset, experiment key or variant at its place in the path) and the rest of the path is well formed
    for it; anything else (a typo) is an error."""
    shape = _schema().get(parts[0])
    if shape is None or i == 0 or len(parts) - 1 > len(shape):
        return False
    return all(parts[j] in shape[j - 1] for j in range(i, len(parts)))


def lookup(values: dict[str, Any], path: str) -> Any:
    """The value at ``path`` (dots); raises :class:`AbsentFromResults` for a preset, experiment or variant these
    results lack, KeyError for any other missing name (a typo in the template)."""
    cur: Any = values
    parts = path.split(".")
    for i, p in enumerate(parts):
        if isinstance(cur, dict) and p in cur:
            cur = cur[p]
        elif isinstance(cur, list) and p.isdigit() and int(p) < len(cur):
            cur = cur[int(p)]
        elif _absent_may_be(parts, i):
            raise AbsentFromResults(f"placeholder {{{{{path}}}}}: {p!r} is not in these results (a subset)")
        else:
            raise KeyError(f"placeholder {{{{{path}}}}}: {p!r} is not in the results")
    return cur


def fill(text: str, values: dict[str, Any]) -> str:
    """``text`` with its placeholders filled from ``values``; one of a condition absent from them reads NA."""

    def one(m: re.Match[str]) -> str:
        try:
            v = lookup(values, m.group(1))
        except AbsentFromResults:
            return NA
        fmt = m.group(2)
        if isinstance(v, dict) and "mean" in v:
            return _num(v)
        return format(v, fmt) if fmt else str(v)

    return PLACEHOLDER.sub(one, text)


def render_template(text: str, values: dict[str, Any], presets: list[str]) -> str:
    """Fill ``text``; a ``<!-- per-preset -->`` block is repeated per preset, with ``P`` in a placeholder's path
    standing for the preset and ``summary.…`` / ``claims.…`` read under it."""

    def bind(p: str) -> Callable[[re.Match[str]], str]:
        def one(m: re.Match[str]) -> str:
            parts = [p if x == "P" else x for x in m.group(1).split(".")]
            if parts == [p]:
                return p
            if parts[0] in ("summary", "claims"):
                parts.insert(1, p)
            return "{{" + ".".join(parts) + (f":{m.group(2)}" if m.group(2) else "") + "}}"

        return one

    def block(m: re.Match[str]) -> str:
        return "".join(PLACEHOLDER.sub(bind(p), m.group(1)) for p in presets)

    return fill(PER_PRESET.sub(block, text), values)


#: the RMS columns of Table 3 compared with the paper's, with their names in the text
ERROR_COLUMNS = (("x", "x"), ("y", "y"), ("z", "z"), ("eps1", "ε1"), ("eps2", "ε2"), ("eps3", "ε3"))


def errors_vs_paper(results: dict[str, Any]) -> dict[str, str]:
    """preset -> a sentence saying, per RMS component, whether its E2 errors are smaller or larger than the
    paper's Table 3 at every period with and without MFF (computed, so the discussion cannot claim the wrong one)."""
    s, t3 = results["summary"], results["paper"]["table3"]
    out = {}
    for p in _presets(s):
        by: dict[str, set[str]] = {}
        example = None
        for k in E2_KEYS:
            for v in ("no_mff", "mff"):
                for col, label in ERROR_COLUMNS:
                    ours, theirs = _get(s[p], (k, v, col, "mean")), _get(t3, (k, v, col))
                    if ours is None or theirs is None:
                        continue
                    by.setdefault(label, set()).add("smaller" if ours < theirs else "larger" if ours > theirs else "=")
                    if example is None and col == "x":
                        T, st = k.removeprefix("e2_T"), _get(s[p], (k, v, col))
                        example = (
                            f"RMS x at T = {T} s, {VARIANT_TEXT[v]}: {_num(st)} mm against the paper's {theirs} mm"
                        )
        if not by:
            out[p] = "These results have no E2 run of this preset to compare with the paper's Table 3."
            continue
        kinds = {
            "smaller in every condition": [lb for lb, k in by.items() if k == {"smaller"}],
            "larger in every condition": [lb for lb, k in by.items() if k == {"larger"}],
            "equal in every condition": [lb for lb, k in by.items() if k == {"="}],
            "smaller in some conditions and larger or equal in others": [
                lb for lb, k in by.items() if k not in ({"smaller"}, {"larger"}, {"="})
            ],
        }
        parts = [f"{what} for {', '.join(labels)}" for what, labels in kinds.items() if labels]
        out[p] = (
            "Our RMS errors against the paper's Table 3 (E2, each period, with and without MFF) are "
            + "; ".join(parts)
            + (f" (e.g. {example})" if example else "")
            + "."
        )
    return out


def _cell(st: dict[str, Any] | None, dirty: bool = False) -> str:
    s = _num(st)
    if st and st.get("mean") is not None and st["n"] < MIN_SEEDS:
        s += f" (n={st['n']})"
    if st and st.get("missing"):
        s += f" [{st['missing']} none]"
    return s + (" †" if dirty else "")


def _missed(cell: dict[str, Any]) -> str:
    return " / ".join(_num(cell.get(k)) for k in ("frames_without_estimate", "frames_without_command", "recorder_lost"))


def _row(labels: list[str], cell: dict[str, Any], cols: tuple[str, ...]) -> str:
    """A table row: labels, the columns' mean ± std (the first marked † when a run was dirty), the misses."""
    values = [_cell(cell[cols[0]], cell["dirty"])] + [_cell(cell[c]) for c in cols[1:]]
    return "| " + " | ".join([*labels, *values, _missed(cell)]) + " |"


def _presets(summary: dict[str, Any]) -> list[str]:
    order = ["paper", "suite", NO_PRESET]
    return [p for p in order if p in summary] + sorted(p for p in summary if p not in order)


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


def _first_failure(failed_attempts: list[dict[str, Any]]) -> str:
    if not failed_attempts:
        return "first attempt not recorded"
    a = failed_attempts[0]
    return f"first attempt: exit {a.get('exit_code', '?')}, {a.get('reason') or 'no reason recorded'}"


def health_lines(results: dict[str, Any], h: dict[str, Any]) -> list[str]:
    """The header's lines on the start commit, the exit codes and the retries (a failed run is a warning), from
    ``h = run_health(results)``."""
    n = len(results["runs"])
    lines: list[str] = []
    if h["failed"]:
        lines += [
            f"**Warning: {len(h['failed'])} of {n} runs failed (non-zero exit code):** "
            + ", ".join(f"{name} (exit {code})" for name, code in h["failed"])
            + ". Their figures are whatever their analysis left; this is not a complete reproduction.",
            "",
        ]
    if h["expected"] is None:
        commit = "The commit the reproduction started at is not recorded in these results."
    elif h["odd"]:
        commit = (
            f"The reproduction started at commit `{h['expected']}`; **{len(h['odd'])} run(s) recorded another "
            f"commit**: {', '.join(h['odd'])}."
        )
    else:
        commit = f"The reproduction started at commit `{h['expected']}`; every run's recorded commit equals it."
    if h["failed"]:
        codes = "Exit codes: see the warning above."
    elif h["no_exit_code"]:
        codes = (
            f"Exit codes: {len(h['no_exit_code'])} of {n} runs have none recorded (results written before the "
            "exit code was recorded); the others exited with 0."
            if len(h["no_exit_code"]) < n
            else "Exit codes: not recorded in these results."
        )
    else:
        codes = "Every run exited with code 0."
    if h["retried"]:
        retries = f"**{len(h['retried'])} run(s) needed a retry** (run again after a failed attempt): " + "; ".join(
            f"{name} ({attempts} attempts; {_first_failure(failed)})" for name, attempts, failed in h["retried"]
        )
        retries += "."
    else:
        retries = "No run needed a retry."
    return lines + [f"{commit} {codes} {retries}", ""]


def header(results: dict[str, Any], source: Path = RESULTS_JSON) -> list[str]:
    cm, prov = results["commits"], results.get("provenance", {})
    lines = [
        "# Reproduction of the paper's experiments",
        "",
        f"<!-- generated by vs_analysis/results_doc.py from {repo_relative(source)} "
        "(vs-run --reproduce; --report-only rebuilds it): do not edit, edit docs/RESULTS.template.md -->",
        "",
        f"Command: `{results.get('command', 'vs-run --reproduce')}`; {results.get('date', prov.get('date', '?'))}; "
        + (f"{prov['cores']} cores {prov.get('cpu_model', '')}; " if "cores" in prov else "")
        + f"jobs {results['jobs']}.",
        "",
    ]
    h = run_health(results)
    lines += health_lines(results, h)
    if cm["one_clean_commit"] and not h["failed"] and not h["odd"]:
        lines.append(f"All {cm['runs']} runs at one commit, `{next(iter(cm['by_commit']))}`, with a clean tree.")
    elif cm["one_clean_commit"]:
        # the tree had no uncommitted changes, but a run failed or differs from the start commit: not "clean"
        lines.append(
            f"All {cm['runs']} runs at one commit, `{next(iter(cm['by_commit']))}`, without uncommitted changes "
            "(see the warnings above)."
        )
    else:
        by = ", ".join(
            f"`{c}` {v['runs']} run(s)" + (f" ({v['dirty']} with uncommitted changes)" if v["dirty"] else "")
            for c, v in cm["by_commit"].items()
        )
        lines += [
            f"**Not a reproduction at one clean commit.** The {cm['runs']} runs come from {cm['distinct']} "
            f"commit(s), {cm['dirty_runs']} of them made with uncommitted changes (marked † in every table): {by}. "
            "Read these numbers as provisional: the document is regenerated at one clean commit by "
            "`vs-run --reproduce` (which refuses a dirty tree and checks every run's commit).",
        ]
    doc = results.get("document")
    if doc and doc.get("commit") != results.get("expected_commit"):
        lines += [
            "",
            (
                f"This document was rebuilt (`vs-run --reproduce --report-only`) at commit `{doc['commit']}` on "
                if doc.get("how", "report-only") == "report-only"
                else f"This document was written at commit `{doc['commit']}` (HEAD moved during the runs) on "
            )
            + f"{doc['date']} from these runs: the figures are the runs'; the text, the claims' verdicts and "
            "causes are that commit's code.",
        ]
    if results.get("quick"):
        lines += ["", "**Quick run (`--quick`): one seed per condition, no spread over seeds.**"]
    if results.get("overrides"):
        lines += ["", f"**Overrides for every run (not the paper's setup):** `{' '.join(results['overrides'])}`."]
    lines += [
        "",
        "Every run is a real graph in lockstep (its figures do not depend on the machine's load). Tables give "
        f"mean ± standard deviation over the seeds (sample std; n < {results['thresholds']['min_seeds']} marked); "
        "the paper's row is beside ours. "
        "Presets:",
        "",
    ]
    lines += [f"- **{p}**: {PRESET_TEXT.get(p, p)}" for p in _presets(results["summary"])]
    return lines + [""]


def summary_block(results: dict[str, Any]) -> list[str]:
    """The short table README repeats (between the results markers)."""
    s, paper = results["summary"], results["paper"]
    lines = [
        f"<!-- {BLOCK}:begin -->",
        "| preset | condition | E1 settling position / orientation [s] | E2 F̄ at T = 60 / 40 / 20 s | "
        "E2 RMS x at T = 60 / 40 / 20 s [mm] | E3 lag x [s] |",
        "|---|---|---|---|---|---|",
    ]
    for v in ("no_mff", "mff"):
        t3 = [paper["table3"][k][v] for k in E2_KEYS]
        e1 = (
            f"{paper['e1_settling_s']['no_mff']}"
            if v == "no_mff"
            else f"{paper['e1_settling_s']['mff_position']} / {paper['e1_settling_s']['mff_orientation']}"
        )
        lines.append(
            f"| {PAPER_ROW} | {VARIANT_TEXT[v]} | {e1} | {' / '.join(str(t['fbar']) for t in t3)} | "
            f"{' / '.join(str(t['x']) for t in t3)} | — |"
        )
    for p in _presets(s):
        for v in ("no_mff", "mff", "mff_ff"):
            if not any(v in s[p].get(k, {}) for k in s[p]):
                continue

            def g(k: str, col: str, p: str = p, v: str = v) -> str:
                return _num(_get(s[p], (k, v, col)))

            dirty = any(_get(s[p], (k, v, "dirty")) for k in s[p])
            lines.append(
                f"| {p}{' †' if dirty else ''} | {VARIANT_TEXT[v]} | {g('e1', 'settling_position_s')} / "
                f"{g('e1', 'settling_orientation_s')} | {' / '.join(g(k, 'fbar') for k in E2_KEYS)} | "
                f"{' / '.join(g(k, 'x') for k in E2_KEYS)} | {g('e3', 'lag_x_s')} |"
            )
    verdicts = "; ".join(
        f"{p}: {results['claims_count'][p]['holds']} of {results['claims_count'][p]['of']} hold" for p in _presets(s)
    )
    lines += ["", f"Claims of the paper (docs/RESULTS.md, claims table): {verdicts}.", f"<!-- {BLOCK}:end -->"]
    return lines


def _section(title: str, columns: list[str]) -> list[str]:
    """A section heading and the header of its table."""
    return [f"## {title}", "", "| " + " | ".join(columns) + " |", "|" + "---|" * len(columns)]


def claims_table(results: dict[str, Any]) -> list[str]:
    lines = _section(
        "The paper's claims, judged by code",
        ["preset", "claim", "verdict", "measured", "cause where it does not hold", "plot"],
    )
    for p in _presets(results["summary"]):
        dirty = " †" if any(cell["dirty"] for key in results["summary"][p].values() for cell in key.values()) else ""
        for c in results["claims"][p].values():
            cause = ""
            if "cause" in c:
                cause = c["cause"] + (
                    f" ([{Path(c['evidence']).name}](../{c['evidence']}))" if c.get("evidence") else ""
                )
            plot = f"[plot]({c['plot']})" if c.get("plot") and (DOCS / c["plot"]).exists() else "—"
            lines.append(f"| {p}{dirty} | {c['claim']} | **{c['verdict']}** | {c['figure']} | {cause} | {plot} |")
    pc = results["paper_claims"]
    lines += [
        "",
        "Thresholds: two means differ when they differ by more than "
        f"{RESOLVE_SE} standard errors of the difference (one seed: by the sign); flat = F̄ range at most "
        f"{FLAT_FBAR} and RMS x max / min at most {FLAT_X_RATIO} over the periods; matches the still camera = within "
        f"{STILL_FBAR} at every period. The same code on the paper's own Table 3: "
        + ", ".join(f"{k} {v}" for k, v in pc.items())
        + ". A cause cites the experiment that isolated it, or says it is not yet isolated.",
        "",
    ]
    return lines


def e1_table(results: dict[str, Any]) -> list[str]:
    s, paper = results["summary"], results["paper"]["e1_settling_s"]
    band = results["thresholds"]["settling_band"]
    lines = [
        "## E1 — step response (still target, constant goal)",
        "",
        f"Paper: {results['paper']['e1_text']}. Settling: every component within the band until the end "
        f"(±{band['position_mm']} mm, ±{band['eps']} in ε; [k none] = k runs never settled).",
        "",
        "| preset | condition | settling position [s] | settling orientation [s] | overshoot [mm] | F̄ | "
        "invalid estimates [%] | frames without estimate / command, recorder lost |",
        "|---|---|---|---|---|---|---|---|",
        f"| {PAPER_ROW} | {VARIANT_TEXT['no_mff']} | {paper['no_mff']} | {paper['no_mff']} | — | — | — | — |",
        f"| {PAPER_ROW} | {VARIANT_TEXT['mff']} | {paper['mff_position']} | {paper['mff_orientation']} "
        "| — | — | — | — |",
    ]
    for p in _presets(s):
        for v, cell in s[p].get("e1", {}).items():
            d = cell["dirty"]
            lines.append(
                f"| {p} | {VARIANT_TEXT[v]} | {_cell(cell['settling_position_s'], d)} | "
                f"{_cell(cell['settling_orientation_s'])} | {_cell(cell['overshoot_mm'])} | {_cell(cell['fbar'])} | "
                f"{_cell(cell['invalid_pct'])} | {_missed(cell)} |"
            )
    return lines + [""]


def e2_table(results: dict[str, Any]) -> list[str]:
    s, t3 = results["summary"], results["paper"]["table3"]
    cols = ("fbar", "x", "y", "z", "eps1", "eps2", "eps3")
    lines = [
        "## E2 — Table 3 (time-varying goal, Eq. 19): ours next to the paper's",
        "",
        "RMS of ᴱ⁰Δψ over the whole run (Eq. 16–18); x, y, z in mm.",
        "",
        "| T [s] | condition | source | F̄ | x | y | z | ε1 | ε2 | ε3 | frames without estimate / command, lost |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for k in E2_KEYS:
        T = k.removeprefix("e2_T")
        for v in ("no_mff", "mff", "mff_ff"):
            if v in t3[k]:
                lines.append(
                    f"| {T} | {VARIANT_TEXT[v]} | {PAPER_ROW} | "
                    + " | ".join(str(t3[k][v][c]) for c in cols)
                    + " | — |"
                )
            for p in _presets(s):
                cell = _get(s[p], (k, v))
                if cell:
                    lines.append(_row([T, VARIANT_TEXT[v], p], cell, cols))
    still = results["paper"].get("still_fbar")
    if still is not None:  # the paper gives the still camera's F̄ only (Sec. 4.3), no errors
        lines.append(f"| still | {VARIANT_TEXT['still']} | {PAPER_ROW} | {still} | — | — | — | — | — | — | — |")
    for p in _presets(s):
        cell = _get(s[p], ("e2_still", "still"))
        if cell:
            lines.append(_row(["still", VARIANT_TEXT["still"], p], cell, cols))
    return lines + [""]


def e3_table(results: dict[str, Any]) -> list[str]:
    s = results["summary"]
    cols = ("fbar", "x", "y", "z", "eps1", "eps2", "eps3", "lag_x_s", "lag_eps2_s")
    lines = [
        "## E3 — moving target (robot turning, Eq. 21)",
        "",
        "The paper reports no table for E3; its claim is that with MFF the hand lags less and the other axes "
        "deviate less. RMS over the whole run; lag of the hand behind the target by cross-correlation.",
        "",
        "| preset | condition | F̄ | x [mm] | y [mm] | z [mm] | ε1 | ε2 | ε3 | lag x [s] | lag ε2 [s] | "
        "frames without estimate / command, lost |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for p in _presets(s):
        for v, cell in s[p].get("e3", {}).items():
            lines.append(_row([p, VARIANT_TEXT[v]], cell, cols))
    return lines + [""]


def _load(results: dict[str, Any]) -> str:
    """The machine's load during the set, when recorded: a load above the jobs means other work ran beside it."""
    load, cores = results.get("provenance", {}).get("load") or {}, results.get("provenance", {}).get("cores", "?")
    if "during_mean" not in load:
        return ""
    return (
        f" (load average during it {load['during_mean']} mean, {load['during_max']} max, on {cores} cores: "
        "a load above the jobs means other work ran beside it)"
    )


def runs_table(results: dict[str, Any]) -> list[str]:
    lines = _section(
        "Runs",
        [
            "run",
            "commit",
            "exit code",
            "attempts",
            "wall [s]",
            "real-time factor",
            "frames without estimate / command",
            "recorder lost",
            "warnings",
        ],
    )
    for raw in results["runs"]:
        r = normalise_run(raw)
        f = r["figures"]

        def n(col: str, f: dict[str, Any] = f) -> str:
            v = column_value(f, col)
            return "—" if v is None else str(round(v, COLUMNS[col][2]) if COLUMNS[col][2] else round(v))

        code = "—" if r["exit_code"] is None else f"{r['exit_code']}" + (" ⚠" if r["exit_code"] != 0 else "")
        attempts = "1" if r["attempts"] == 1 else f"**{r['attempts']}** ({_first_failure(r['failed_attempts'])})"
        lines.append(
            f"| {r['name']} | `{r['commit'][:10]}`{' †' if r['dirty'] else ''} | {code} | {attempts} | "
            f"{n('wall_s')} | {n('rtf')} | "
            f"{n('frames_without_estimate')} / {n('frames_without_command')} | {n('recorder_lost')} | "
            f"{len(f.get('warnings', []))} |"
        )
    tb, est = results["timing_by_experiment"], results["timing_estimate"]
    lines += [
        "",
        "Wall time per run by experiment (jobs "
        + str(results["jobs"])
        + "): "
        + "; ".join(f"{k} {_num(v)} s" for k, v in tb.items())
        + (
            f"; the whole set took {results['wall_s_total']} s{_load(results)}." if results.get("wall_s_total") else "."
        ),
    ]
    if resumed := results.get("resumed"):
        lines.append(
            f"This set was resumed (`--resume`): {len(resumed['kept'])} of {len(results['runs'])} runs were kept from "
            f"an earlier invocation at the same commit, and the last invocation took "
            f"{resumed['wall_s_this_invocation']} s, so the whole set's wall time was not measured."
        )
    if est.get("estimate_min") is not None:
        lines.append(
            f"**How long the full reproduction takes (an estimate, not a measurement):** about "
            f"{est['estimate_min']} min at jobs {est['jobs']}, from a straight-line fit of these "
            f"{est['runs_fitted']} runs' wall time against their simulated time ({est['startup_s']} s per run "
            f"plus {est['wall_per_sim_s']} s per simulated second) applied to the full plan ({est['plan_runs']} runs, "
            f"{est['plan_sim_s']} simulated seconds); these runs' cameras and load may differ from the full "
            "reproduction's. The full run's measured total replaces it. Jobs 2 is not measured here."
            if not results.get("wall_s_total") or est["plan_runs"] != len(results["runs"])
            else f"The full reproduction took {results['wall_s_total']} s at jobs {est['jobs']} (measured)."
        )
    lines.append("")
    return lines


def plots_section() -> list[str]:
    names = {
        "e1_hand_pose.png": "E1: the hand pose against time, with and without MFF on the same axes",
        "e2_table3.png": "E2: Table 3 as bars per period, ours beside the paper's",
        "e3_turn.png": "E3: the target's and the hand's angle against time, and the lag",
    }
    lines = ["## Plots", ""]
    for f, what in names.items():
        lines.append(
            f"- {what}: "
            + (
                f"![{f}](results/{f})"
                if (DOCS / "results" / f).exists()
                else "not made: it is drawn from the runs' MCAPs, which these results do not have here"
            )
        )
    return lines + [""]


def render(results: dict[str, Any], template: str | None = None, source: Path = RESULTS_JSON) -> str:
    """RESULTS.md's text from ``results`` (read from ``source``, which the header names)."""
    presets = _presets(results["summary"])
    lines = header(results, source)
    lines += ["## Summary", "", *summary_block(results), ""]
    lines += claims_table(results) + e1_table(results) + e2_table(results) + e3_table(results)
    lines += plots_section()
    if template is None and TEMPLATE.exists():
        template = TEMPLATE.read_text()
    if template:
        values = results | {"errors_vs_paper": errors_vs_paper(results)}
        lines += [render_template(template, values, presets).rstrip(), ""]
    lines += runs_table(results)
    lines += [
        "## Deviations from the paper",
        "",
        "Listed once, with their measured justification, in [DEVIATIONS.md](DEVIATIONS.md).",
    ]
    return "\n".join(lines) + "\n"


# --- files -------------------------------------------------------------------------------------------------
def replace_block(text: str, block: str, name: str = BLOCK) -> str:
    """``text`` with its ``<!-- name:begin -->`` ... ``<!-- name:end -->`` block replaced by ``block``."""
    begin, end = f"<!-- {name}:begin -->", f"<!-- {name}:end -->"
    i, j = text.find(begin), text.find(end)
    if i < 0 or j < i:
        raise ValueError(f"no {begin} ... {end} block")
    return text[:i] + block.strip() + text[j + len(end) :]


def extract_block(text: str, name: str = BLOCK) -> str:
    begin, end = f"<!-- {name}:begin -->", f"<!-- {name}:end -->"
    i, j = text.find(begin), text.find(end)
    if i < 0 or j < i:
        raise ValueError(f"no {begin} ... {end} block")
    return text[i : j + len(end)]


def build(results_path: Path = RESULTS_JSON, doc: Path = RESULTS_MD, readme: Path | None = README) -> dict[str, Any]:
    """Complete results.json (derived sections), write RESULTS.md and README's results block; returns it."""
    results = complete(json.loads(results_path.read_text()))
    results_path.write_text(json.dumps(results, indent=1, ensure_ascii=False, default=float) + "\n")
    text = render(results, source=results_path)
    doc.write_text(text)
    if readme is not None and readme.exists():
        readme.write_text(replace_block(readme.read_text(), extract_block(text)))
    return results


# --- the number check (tests/unit/test_results_doc.py) -----------------------------------------------------
NUMBER = re.compile(r"(?<![\w.])[-−]?\d+(?:\.\d+)?(?![\w])")
#: contexts whose digits are not results: code spans, link targets, HTML comments, equation/table/section
#: references, component names (ε1, E2, T60).
IGNORED = (
    re.compile(r"`[^`]*`"),
    re.compile(r"\]\([^)]*\)"),
    re.compile(r"<!--.*?-->", re.S),
    re.compile(r"\b(?:Eq|Eqs|Table|Sec|Fig)\.? ?\d+(?:[.–-]\d+)*"),
    re.compile(r"[A-Za-zεψΔ_]\d+"),
    re.compile(r"#\d+"),
    re.compile(r"\(\d\)"),  # ψ(0): the value at time zero
    re.compile(r"PA-10|1-Step"),  # the robot's and the GA's names
)


def numbers_in(text: str) -> list[str]:
    for pat in IGNORED:
        text = pat.sub(" ", text)
    return [m.group(0).replace("−", "-") for m in NUMBER.finditer(text)]


def leaf_strings(obj: Any, out: set[str] | None = None) -> set[str]:
    """Every number of a JSON document, as the strings it may be printed as (itself, and rounded to 0-4
    digits), plus the numbers inside its strings."""
    out = set() if out is None else out
    if isinstance(obj, bool) or obj is None:
        return out
    if isinstance(obj, (int, float)):
        x = float(obj)
        out.add(str(obj))
        for d in range(5):
            out.add(f"{x:.{d}f}")
            out.add(f"{round(x, d):g}")
        return out
    if isinstance(obj, str):
        out.update(numbers_in(obj))
        return out
    items: Iterable[Any] = obj.values() if isinstance(obj, dict) else obj
    for v in items:
        leaf_strings(v, out)
    if isinstance(obj, dict):
        for k in obj:
            out.update(numbers_in(str(k)))
    return out


def foreign_numbers(text: str, sources: Iterable[Any]) -> list[str]:
    """Numbers in ``text`` that none of ``sources`` (JSON documents) contains."""
    known: set[str] = set()
    for s in sources:
        leaf_strings(s, known)
    return [n for n in numbers_in(text) if n not in known and n.lstrip("-") not in known]


def template_literals(template: str) -> list[str]:
    """Numbers a template states outside its placeholders (must be none: numbers come from results.json)."""
    return numbers_in(PLACEHOLDER.sub(" ", template))


# --- DEVIATIONS.md -----------------------------------------------------------------------------------------
def write_deviations(
    src: Path = DEVIATIONS_JSON, template: Path = DEVIATIONS_TEMPLATE, out: Path = DEVIATIONS_MD
) -> Path:
    doc = json.loads(src.read_text())
    values = {"f": doc["figures"], "provenance": doc["provenance"]}
    body = fill(template.read_text(), values | {"e1_table": "\n".join(_e1_shift_rows(doc["figures"]))})
    out.write_text(body)
    return out


def _e1_shift_rows(fig: dict[str, Any]) -> list[str]:
    rows = [
        "| shift towards the base [m] | goal reached | elbow at the start [deg] | elbow at the goal [deg] | "
        "κ at the goal | κ max on the path | goal camera from the shoulder [m] |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in fig["e1"]["rows"]:
        mark = " (chosen)" if r["shift_m"] == fig["e1"]["chosen_shift_m"] else ""
        rows.append(
            f"| {r['shift_m']}{mark} | {'yes' if r.get('goal_reached') else 'no'} | {r.get('elbow_start_deg', '—')} | "
            f"{r.get('elbow_goal_deg', '—')} | {r.get('kappa_goal', '—')} | {r.get('kappa_path_max', '—')} | "
            f"{r.get('goal_from_shoulder_m', '—')} |"
        )
    return rows
