"""The paper's claims and their verdicts, computed from a preset's summary (runs -> condition stats,
:mod:`vs_analysis.runs`), with where each does not hold the cause: the experiment that isolated it, or "not yet
isolated". Also whether a preset's absolute errors are smaller or larger than the paper's Table 3.

Thresholds (also printed under the claims table): two conditions differ when their means differ by more than
``RESOLVE_SE`` standard errors of the difference (one seed: by the sign alone, marked); "flat" means F̄ varies by
at most ``FLAT_FBAR`` over the three periods and the x RMS by at most a factor ``FLAT_X_RATIO``; "F̄ matches the
still camera" means within ``STILL_FBAR`` of the still-camera run's F̄ at every period. A run that never settled
has no settling time: MFF "settles faster" only when its runs settle (none settling in either variant: does not
hold). The paper preset's recognition cause (``PAPER_GA_CAUSE``) is attached only where every condition a claim
compares had at least ``GA_FAILS_INVALID_PCT`` % invalid estimates. The causes' words are docs/RESULTS.prose.toml
(:mod:`vs_analysis.prose`); the numbers they rest on are read from the benchmark they cite."""

from __future__ import annotations

import json
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any

from .paths import REPO
from .prose import CAUSES, FRESH_GA_QUOTED, PAPER_GA_CAUSE
from .runs import E2_KEYS, VARIANT_TEXT, get, presets
from .statistics import format_stat, less, runs_of, settles_less

FLAT_FBAR = 0.01
FLAT_X_RATIO = 1.25
STILL_FBAR = 0.01
#: PAPER_GA_CAUSE (the paper GA does not find the marker) is named only when every condition a claim compares had
#: at least this mean percentage of frames without a valid estimate; below it the cause is "not yet isolated".
GA_FAILS_INVALID_PCT = 20.0

NOT_ISOLATED = "cause not yet isolated"
NOT_APPLICABLE = "not applicable"
NOT_MEASURED = "no run of these results has the figure (analysed before the figure existed)"
NOT_RUN = "these results have no run of this condition (a subset of the reproduction)"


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


def _invalid_range(cells: dict[str, Any], compared: Iterable[tuple[str, str]]) -> tuple[float, float] | None:
    """(lowest, highest) mean invalid-estimate percentage over the compared (key, variant) conditions; None when
    one of them lacks the figure."""
    vals = [get(cells, (k, v, "invalid_pct", "mean")) for k, v in compared]
    if not vals or any(x is None for x in vals):
        return None
    return min(vals), max(vals)


def _share(got: tuple[float, float]) -> str:
    lo, hi = got
    return f"{lo} %" if lo == hi else f"{lo} to {hi} %"


def _paper_cause(cells: dict[str, Any], compared: tuple[tuple[str, str], ...]) -> tuple[str, str | None]:
    """PAPER_GA_CAUSE with the measured invalid-estimate share it rests on, when that share is high (at least
    GA_FAILS_INVALID_PCT in every compared condition); otherwise "not yet isolated" with the measured share."""
    got = _invalid_range(cells, compared)
    if got is None:
        return NOT_ISOLATED, None
    share = _share(got)
    if got[0] >= GA_FAILS_INVALID_PCT:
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
        cause, evidence = (
            f"{NOT_ISOLATED} (invalid estimates in {_share(got)} of the frames of the compared conditions)",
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
            figures.append(
                f"{label} {format_stat(a)} {unit} with MFF against {format_stat(b)} {unit} without".replace("  ", " ")
            )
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


def _settling_figure(label: str, on: dict[str, Any] | None, off: dict[str, Any] | None) -> str:
    if runs_of(on) and runs_of(off) and on and off and not on["missing"] and not off["missing"]:
        return f"{label} {format_stat(on)} s with MFF against {format_stat(off)} s without"

    def part(st: dict[str, Any] | None, what: str) -> str:
        n = 0 if not st else st.get("n", 0)
        return f"{n} of {runs_of(st)}{what}" + (f" ({format_stat(st)} s)" if n else "")

    return f"{label}: settled in {part(on, ' runs with MFF')}, {part(off, ' without')}"


# --- E2: the trend over the goal's period ------------------------------------------------------------------
#: what an E2 judge returns: verdict, measured figure, the (key, variant) conditions compared, whether a compared
#: condition was not run (a subset)
E2Judgement = tuple[str, str, tuple[tuple[str, str], ...], bool]
_ALL_PERIODS_MISSING = "no E2 runs {} MFF at every period in these results"


def _e2_stats(cells: dict[str, Any], variant: str, col: str) -> list[Any]:
    """The stat (or None) of ``col`` at T = 60, 40, 20 s."""
    return [get(cells, (k, variant, col)) for k in E2_KEYS]


def _e2_not_run(cells: dict[str, Any], variant: str) -> bool:
    return not all(get(cells, (k, variant)) for k in E2_KEYS)


def _no_mean(stats: list[Any]) -> bool:
    return any(s is None or s.get("mean") is None for s in stats)


def _e2_no_mff_degrades(cells: dict[str, Any], one: bool, still: dict[str, Any] | None) -> E2Judgement:
    f_no, x_no = _e2_stats(cells, "no_mff", "fbar"), _e2_stats(cells, "no_mff", "x")
    if _no_mean(f_no + x_no):
        verdict = "not measured"
    else:
        parts = [less(f_no[2], f_no[0]), less(x_no[0], x_no[2])]
        mono = (
            f_no[0]["mean"] > f_no[1]["mean"] > f_no[2]["mean"] and x_no[0]["mean"] < x_no[1]["mean"] < x_no[2]["mean"]
        )
        verdict = _verdict(parts, one) if mono or "greater" in parts else "does not hold"
    not_run = _e2_not_run(cells, "no_mff")
    figure = (
        _ALL_PERIODS_MISSING.format("without")
        if not_run
        else "no MFF, T = 60 / 40 / 20 s: F̄ "
        + " / ".join(format_stat(s) for s in f_no)
        + "; RMS x "
        + " / ".join(format_stat(s) for s in x_no)
        + " mm"
    )
    return verdict, figure, tuple((k, "no_mff") for k in E2_KEYS), not_run


def _e2_mff_flat(cells: dict[str, Any], one: bool, still: dict[str, Any] | None) -> E2Judgement:
    f_on, x_on = _e2_stats(cells, "mff", "fbar"), _e2_stats(cells, "mff", "x")
    not_run = _e2_not_run(cells, "mff")
    if _no_mean(f_on + x_on):
        verdict, figure = "not measured", _ALL_PERIODS_MISSING.format("with") if not_run else "—"
    else:
        f_range = round(max(s["mean"] for s in f_on) - min(s["mean"] for s in f_on), 4)
        x_ratio = round(max(s["mean"] for s in x_on) / max(min(s["mean"] for s in x_on), 1e-9), 2)
        verdict = "holds" if f_range <= FLAT_FBAR and x_ratio <= FLAT_X_RATIO else "does not hold"
        figure = (
            "MFF, T = 60 / 40 / 20 s: F̄ "
            + " / ".join(format_stat(s) for s in f_on)
            + f" (range {f_range}); RMS x "
            + " / ".join(format_stat(s) for s in x_on)
            + f" mm (max / min {x_ratio})"
        )
    return verdict, figure, tuple((k, "mff") for k in E2_KEYS), not_run


def _e2_mff_matches_still(cells: dict[str, Any], one: bool, still: dict[str, Any] | None) -> E2Judgement:
    f_on = _e2_stats(cells, "mff", "fbar")
    not_run, no_still = _e2_not_run(cells, "mff"), not get(cells, ("e2_still", "still"))
    if still is None or still.get("mean") is None or _no_mean(f_on):
        verdict = "not measured"
        figure = (
            "no still-camera run in these results"
            if no_still
            else _ALL_PERIODS_MISSING.format("with")
            if not_run
            else "—"
        )
    else:
        gaps = [round(abs(s["mean"] - still["mean"]), 4) for s in f_on]
        verdict = "holds" if max(gaps) <= STILL_FBAR else "does not hold"
        figure = f"still camera F̄ {format_stat(still)}; MFF at T = 60 / 40 / 20 s differs by " + " / ".join(
            map(str, gaps)
        )
    return verdict, figure, (*((k, "mff") for k in E2_KEYS), ("e2_still", "still")), not_run or no_still


#: The claims on E2's trend: id -> (claim, threshold text, judge). The plot of each is Table 3's bars.
E2_CLAIMS: dict[str, tuple[str, str, Callable[[dict[str, Any], bool, dict[str, Any] | None], E2Judgement]]] = {
    "e2_no_mff_degrades": (
        "E2: without MFF F̄ falls and the errors grow as T shrinks",
        "F̄ decreasing and RMS x (the axis the goal moves along) increasing from T = 60 to 20 s, "
        "the end points resolved",
        _e2_no_mff_degrades,
    ),
    "e2_mff_flat": (
        "E2: with MFF F̄ and the errors stay flat as T shrinks",
        f"F̄ range over T at most {FLAT_FBAR}, RMS x max / min at most {FLAT_X_RATIO}",
        _e2_mff_flat,
    ),
    "e2_mff_matches_still": (
        "E2: with MFF F̄ matches the still camera's",
        f"|F̄(MFF, T) − F̄(still)| at most {STILL_FBAR} at every T",
        _e2_mff_matches_still,
    ),
}
E2_PLOT = "results/e2_table3.png"
#: every claim's id, in the claims table's order
CLAIM_IDS = (*(k for k in PAIR_CLAIMS if k[:2] == "e1"), *E2_CLAIMS, *(k for k in PAIR_CLAIMS if k[:2] == "e3"))


def claims_for(cells: dict[str, Any], preset: str, still: dict[str, Any] | None = None) -> dict[str, Any]:
    """The paper's claims, judged on one preset's summary (``cells``: key -> variant -> column -> stat; ``still``:
    the still camera's F̄ stat)."""
    one = any(get(cells, (k, v, "fbar", "n")) == 1 for k in cells for v in cells[k])
    out: dict[str, dict[str, Any]] = {}
    for claim_id in CLAIM_IDS:
        if claim_id in PAIR_CLAIMS:
            out[claim_id] = _pair_claim(cells, preset, one, claim_id, *PAIR_CLAIMS[claim_id])
            continue
        text, threshold, judge = E2_CLAIMS[claim_id]
        verdict, figure, compared, not_run = judge(cells, one, still)
        out[claim_id] = _claim(
            text, verdict, figure, threshold, claim_id, preset, E2_PLOT, cells=cells, compared=compared, not_run=not_run
        )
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
        still = get(cells, ("e2_still", "still", "fbar"))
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


# --- the absolute errors against the paper's -----------------------------------------------------------------
#: the RMS columns of Table 3 compared with the paper's, with their names in the text
ERROR_COLUMNS = (("x", "x"), ("y", "y"), ("z", "z"), ("eps1", "ε1"), ("eps2", "ε2"), ("eps3", "ε3"))


def errors_vs_paper(results: dict[str, Any]) -> dict[str, str]:
    """preset -> a sentence saying, per RMS component, whether its E2 errors are smaller or larger than the
    paper's Table 3 at every period with and without MFF (computed, so the discussion cannot claim the wrong one)."""
    s, t3 = results["summary"], results["paper"]["table3"]
    out = {}
    for p in presets(s):
        by: dict[str, set[str]] = {}
        example = None
        for k in E2_KEYS:
            for v in ("no_mff", "mff"):
                for col, label in ERROR_COLUMNS:
                    ours, theirs = get(s[p], (k, v, col, "mean")), get(t3, (k, v, col))
                    if ours is None or theirs is None:
                        continue
                    by.setdefault(label, set()).add("smaller" if ours < theirs else "larger" if ours > theirs else "=")
                    if example is None and col == "x":
                        T, st = k.removeprefix("e2_T"), get(s[p], (k, v, col))
                        example = (
                            f"RMS x at T = {T} s, {VARIANT_TEXT[v]}: {format_stat(st)} mm against the paper's "
                            f"{theirs} mm"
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
