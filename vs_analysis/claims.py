"""The paper's claims and their verdicts, computed from a preset's summary (runs -> condition stats,
:mod:`vs_analysis.runs`), with where each does not hold the cause: the experiment that isolated it, or "not yet
isolated". Also whether a preset's absolute errors are smaller or larger than the paper's Table 3.

Every claim (``CLAIMS``) states its metric, its test and threshold, and its minimum effect: the smallest difference
that matters for the experiment, with the reason (``MIN_EFFECT``). A difference is judged by
:mod:`vs_analysis.statistics`: means by the 95 % confidence interval of the difference (Welch), which must exclude
zero with the difference at least the minimum effect; a difference whose interval lies within ± the minimum
effect is negligible (the claim does not hold); the settling times by a one-sided Gehan rank test (a run that
never settled is censored at the run's duration, not dropped); "flat" and "matches the still camera" by
equivalence (TOST) within a margin. With one seed (the paper's own numbers) the sign and size of the difference
decide, marked. The E3 lags at the cross-correlation's search limit are not lags: they are left out and counted.
A claim whose figure the results lack (analysed before vs_analysis/metrics.py computed it) says "not measured"
and names the figure.

The paper preset's recognition cause (``PAPER_GA_CAUSE``) is attached only where every condition a claim compares
had at least ``GA_FAILS_INVALID_PCT`` % invalid estimates. The causes' words are docs/RESULTS.prose.toml
(:mod:`vs_analysis.prose`); the numbers they rest on are read from the benchmark they cite."""

from __future__ import annotations

import json
import math
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any, NamedTuple

from vs_interfaces import paper as _paper

from .paths import REPO
from .prose import CAUSES, FRESH_GA_QUOTED, PAPER_GA_CAUSE
from .runs import E2_KEYS, LAG_SEARCH_S, NOT_YET_ANALYSED, VARIANT_TEXT, get, presets
from .statistics import (
    ALPHA,
    compare_censored,
    compare_means,
    equivalent,
    format_ci,
    format_stat,
    observations,
    runs_of,
    values_of,
)

#: equivalence margins (TOST): "flat" over the periods and "matches the still camera"
FLAT_FBAR = 0.01
FLAT_X_RATIO = 1.25
STILL_FBAR = 0.01
#: the minimum effects: the smallest difference each claim counts
MIN_SETTLING_S = 2.0
MIN_BAND_EXITS = 1.0
MIN_OSCILLATION_S = 2.0
MIN_FBAR = 0.005
MIN_MM = 1.0
MIN_EPS = 0.001
MIN_LAG_S = 0.1
#: PAPER_GA_CAUSE (the paper GA does not find the marker) is named only when every condition a claim compares had
#: at least this mean percentage of frames without a valid estimate; below it the cause is "not yet isolated".
GA_FAILS_INVALID_PCT = 20.0

NOT_ISOLATED = "cause not yet isolated"
NOT_APPLICABLE = "not applicable"
NOT_MEASURED = "no run of these results has the figure (analysed before the figure existed)"
NOT_YET = "not measured in these results: needs the figure {}, which their analysis predates"
E2_PLOT = "results/e2_table3.png"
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


# --- the claims' rows ------------------------------------------------------------------------------------------
class Judgement(NamedTuple):
    """What a claim's judge found: the verdict, the measured figure, the (key, variant) conditions compared,
    whether a compared condition was not run (a subset), and why it is not measured (the figure it needs)."""

    verdict: str
    figure: str
    compared: tuple[tuple[str, str], ...]
    not_run: bool = False
    why: str | None = None


class Claim(NamedTuple):
    """One of the paper's claims as a test: the claim, the metric, the test with its threshold, the minimum
    effect (with its reason), the plot, and the judge (cells -> Judgement)."""

    text: str
    metric: str
    threshold: str
    min_effect: str
    plot: str | None
    judge: Callable[[dict[str, Any]], Judgement]


def _claim(claim_id: str, preset: str, j: Judgement, cells: dict[str, Any]) -> dict[str, Any]:
    """One claim's row; where it does not hold, the cause: the isolating experiment of ``CAUSES``, else (preset
    ``paper``) ``PAPER_GA_CAUSE`` gated on the compared conditions' invalid estimates, else not isolated; where
    it is not measured, why (the figure it needs, or the condition not run)."""
    c = CLAIMS[claim_id]
    out = {
        "claim": c.text,
        "verdict": j.verdict,
        "figure": j.figure,
        "metric": c.metric,
        "threshold": c.threshold,
        "min_effect": c.min_effect,
        "plot": c.plot,
    }
    if j.verdict.startswith("holds"):
        return out
    specific = CAUSES.get(claim_id, {}).get(preset) or CAUSES.get(claim_id, {}).get("*")
    cause: str
    evidence: str | None
    if j.verdict.startswith("not measured"):
        cause, evidence = (NOT_RUN if j.not_run else j.why or NOT_MEASURED), None
    elif specific:
        cause, evidence = specific
    elif preset in ("paper", "paper_random_start"):  # gated on the GA failing (its invalid share)
        cause, evidence = _paper_cause(cells, j.compared)
    elif preset.startswith("paper") and (got := _invalid_range(cells, j.compared)) is not None:
        cause, evidence = (
            f"{NOT_ISOLATED} (invalid estimates in {_share(got)} of the frames of the compared conditions)",
            None,
        )
    else:
        cause, evidence = NOT_ISOLATED, None
    return out | {"cause": cause, "evidence": evidence}


# --- one comparison --------------------------------------------------------------------------------------------
#: what a comparison's outcome means for a claim that wants the first condition lower (better) than the second
OUTCOME_TEXT = {
    "better": "MFF better by at least the minimum effect",
    "worse": "MFF worse by at least the minimum effect",
    "negligible": "the difference is below the minimum effect",
    "within spread": "not resolved",
    "missing": "not measured",
    "invalid": "no valid figure",
}
_AS = {"less": "better", "greater": "worse"}


def _flip(d: dict[str, Any]) -> dict[str, Any]:
    """A comparison of b − a read as a − b (the difference and its interval negated)."""
    out = dict(d)
    if "diff" in d:
        out["diff"] = -d["diff"]
    if "ci" in d:
        out["ci"] = [-d["ci"][1], -d["ci"][0]]
    return out


def better(
    a: dict[str, Any] | None, b: dict[str, Any] | None, min_effect: float, *, higher: bool = False
) -> dict[str, Any]:
    """Condition a against b on one column's stats: the comparison of their runs' values with the outcome read
    as better / worse (lower is better, or ``higher``), negligible, within spread or missing; diff is a − b."""
    va, vb = values_of(a), values_of(b)
    if higher:
        d = _flip(compare_means(vb, va, min_effect))
    else:
        d = compare_means(va, vb, min_effect)
    return d | {"outcome": _AS.get(d["outcome"], d["outcome"])}


def _digits(x: float) -> str:
    """A difference as the claims print it: four significant digits, never in exponent notation."""
    if x == 0 or not math.isfinite(x):
        return "0" if x == 0 else str(x)
    places = max(0, 3 - int(math.floor(math.log10(abs(x)))))
    return f"{x:.{places}f}".rstrip("0").rstrip(".") if places else f"{x:.0f}"


def _diff_text(d: dict[str, Any], unit: str) -> str:
    """The difference a comparison found, as the claims print it."""
    u = f" {unit}" if unit else ""
    if d.get("events") and not d["events"][0]:
        return str(d["test"])
    if "p_less" in d:
        s = f"Gehan one-sided p = {d['p_less']} (MFF earlier by the minimum effect), {d['p_greater']} (later)"
    elif "diff" not in d:
        s = d["test"]
    elif "ci" in d:
        s = f"difference {_digits(d['diff'])}{u} ({d['test']} {_digits(d['ci'][0])} to {_digits(d['ci'][1])})"
    else:
        s = f"difference {_digits(d['diff'])}{u} ({d['test']})"
    return f"{s}: {OUTCOME_TEXT.get(d['outcome'], d['outcome'])}"


def _pair_text(label: str, on: dict[str, Any] | None, off: dict[str, Any] | None, unit: str, d: dict[str, Any]) -> str:
    return f"{label} {format_ci(on, unit)} with MFF against {format_ci(off, unit)} without; {_diff_text(d, unit)}"


#: what an equivalence test's outcome means
EQUIVALENCE_TEXT = {
    "negligible": "equivalent",
    "within spread": "not resolved",
    "less": "beyond the margin",
    "greater": "beyond the margin",
    "missing": "not measured",
}


def _equivalence_text(e: dict[str, Any]) -> str:
    interval = f" {_digits(e['ci'][0])} to {_digits(e['ci'][1])}" if "ci" in e else ""
    return f"difference {_digits(e.get('diff', 0.0))} ({e['test']}{interval}): {EQUIVALENCE_TEXT[e['outcome']]}"


def _verdict(outcomes: list[str], one_seed: bool) -> str:
    """A claim that needs every part better: holds when all are; does not hold when one is worse, or one is
    negligible (a difference too small to matter); not resolved otherwise."""
    mark = " (one seed)" if one_seed else ""
    if "missing" in outcomes:
        return "not measured"
    if all(o == "better" for o in outcomes):
        return "holds" + mark
    if "worse" in outcomes:
        return "does not hold" + mark
    if "negligible" in outcomes:
        return "does not hold (a difference below the minimum effect)" + mark
    if "invalid" in outcomes:
        return "not resolved (a compared condition has no valid figure)"
    return "not resolved (within the spread over seeds)"


def _one_seed(*ds: dict[str, Any]) -> bool:
    return any(d.get("one_seed") for d in ds)


def _cond(cells: dict[str, Any], key: str, variant: str) -> dict[str, Any]:
    return cells.get(key, {}).get(variant, {}) or {}


def _not_run(what: str, compared: tuple[tuple[str, str], ...]) -> Judgement:
    return Judgement("not measured", f"no {what} in these results", compared, not_run=True)


def _pair(
    cells: dict[str, Any], key: str
) -> tuple[dict[str, Any], dict[str, Any], tuple[tuple[str, str], ...], Judgement | None]:
    """An experiment's conditions with and without MFF, the two compared, and the judgement when one was not run."""
    on, off = _cond(cells, key, "mff"), _cond(cells, key, "no_mff")
    compared = ((key, "mff"), (key, "no_mff"))
    return on, off, compared, None if on and off else _not_run(f"{key.upper()} runs with and without MFF", compared)


# --- E1 --------------------------------------------------------------------------------------------------------
def _censored(cell: dict[str, Any], col: str, at_run_end: bool = True) -> list[tuple[float, bool]]:
    """A condition's runs' times (or counts) of ``col``, a run without it censored: at the run's end
    (``at_run_end``: a time), or above any value (a count)."""
    st = cell.get(col) or {}
    vals = st.get("values")
    if vals is None:  # a stat without the runs' values (the paper's numbers): its mean, one run
        vals = [st.get("mean")] if st.get("n") else [None] * int(st.get("missing", 0))
    return observations(vals, cell.get("duration_s") if at_run_end else None)


def _settling_text(label: str, on: dict[str, Any], off: dict[str, Any], col: str, d: dict[str, Any]) -> str:
    def part(cell: dict[str, Any], what: str) -> str:
        st = cell.get(col)
        n = 0 if not st else st.get("n", 0)
        return f"{n} of {runs_of(st)}{what}" + (f" ({format_ci(st, 's')})" if n else "")

    return f"{label}: settled in {part(on, ' runs with MFF')}, {part(off, ' without')}; {_diff_text(d, 's')}"


def _e1_settles_faster(cells: dict[str, Any]) -> Judgement:
    on, off, compared, not_run = _pair(cells, "e1")
    if not_run:
        return not_run
    outcomes, figures, ds = [], [], []
    for col, label in (
        ("settling_position_s", "settling position"),
        ("settling_orientation_s", "settling orientation"),
    ):
        d = compare_censored(_censored(on, col), _censored(off, col), MIN_SETTLING_S)
        d |= {"outcome": _AS.get(d["outcome"], d["outcome"])}
        if not d.get("events", [1])[0]:
            d["test"] = "no run with MFF settled within the run: it cannot settle faster"
        outcomes.append(d["outcome"])
        figures.append(_settling_text(label, on, off, col, d))
        ds.append(d)
    return Judgement(_verdict(outcomes, _one_seed(*ds)), "; ".join(figures), compared)


def _e1_oscillates_less(cells: dict[str, Any]) -> Judgement:
    on, off, compared, not_run = _pair(cells, "e1")
    if not_run:
        return not_run
    cols = (
        ("band_exits", "band exits after the first entry", "", MIN_BAND_EXITS),
        ("oscillation_s", "oscillation (first entry to the last return into the band)", "s", MIN_OSCILLATION_S),
    )
    if not any(values_of(c.get(col)) for c in (on, off) for col, *_ in cols):
        overshoot = (
            f"these runs have the overshoot only ({format_ci(on.get('overshoot_mm'), 'mm')} with MFF against "
            f"{format_ci(off.get('overshoot_mm'), 'mm')} without): how far the hand passed the goal once, not "
            "a sustained oscillation"
        )
        figures = ", ".join(NOT_YET_ANALYSED[c] for c, *_ in cols)
        return Judgement("not measured", overshoot, compared, why=NOT_YET.format(figures))
    outcomes, texts, ds = [], [], []
    for col, label, unit, minimum in cols:
        d = compare_censored(_censored(on, col, unit == "s"), _censored(off, col, unit == "s"), minimum)
        d |= {"outcome": _AS.get(d["outcome"], d["outcome"])}
        if not d.get("events", [1])[0]:
            d["test"] = "no run with MFF entered the settling band: it cannot oscillate less about the goal"
        outcomes.append(d["outcome"])
        texts.append(_pair_text(label, on.get(col), off.get(col), unit, d))
        ds.append(d)
    amp_on, amp_off = format_ci(on.get("oscillation_mm"), "mm"), format_ci(off.get("oscillation_mm"), "mm")
    amp = f"amplitude {amp_on} with MFF, {amp_off} without"
    return Judgement(_verdict(outcomes, _one_seed(*ds)), "; ".join([*texts, amp]), compared)


# --- E2 --------------------------------------------------------------------------------------------------------
def _e2_stats(cells: dict[str, Any], variant: str, col: str) -> list[Any]:
    """The stat (or None) of ``col`` at T = 60, 40, 20 s."""
    return [get(cells, (k, variant, col)) for k in E2_KEYS]


def _e2_not_run(cells: dict[str, Any], variant: str) -> bool:
    return not all(get(cells, (k, variant)) for k in E2_KEYS)


def _no_mean(stats: list[Any]) -> bool:
    return any(s is None or s.get("mean") is None for s in stats)


def _means(stats: list[Any]) -> str:
    return " / ".join(format_stat(s) for s in stats)


_ALL_PERIODS = "E2 runs {} MFF at every period"


def _e2_trend(
    cells: dict[str, Any], variant: str
) -> tuple[list[Any], list[Any], tuple[tuple[str, str], ...], Judgement | None]:
    """F̄ and RMS x of one variant at T = 60, 40, 20 s, the conditions compared, and the judgement when a period
    was not run or has no figure."""
    compared = tuple((k, variant) for k in E2_KEYS)
    f, x = _e2_stats(cells, variant, "fbar"), _e2_stats(cells, variant, "x")
    if _e2_not_run(cells, variant):
        return f, x, compared, _not_run(_ALL_PERIODS.format("with" if variant == "mff" else "without"), compared)
    if _no_mean(f + x):
        return f, x, compared, Judgement("not measured", "—", compared)
    return f, x, compared, None


def _e2_no_mff_degrades(cells: dict[str, Any]) -> Judgement:
    f_no, x_no, compared, missing = _e2_trend(cells, "no_mff")
    if missing:
        return missing
    # F̄ falls (T = 20 s against T = 60 s: "better" = lower) and RMS x grows ("better" = higher)
    df = better(f_no[2], f_no[0], MIN_FBAR)
    dx = better(x_no[2], x_no[0], MIN_MM, higher=True)
    mono = f_no[0]["mean"] > f_no[1]["mean"] > f_no[2]["mean"] and x_no[0]["mean"] < x_no[1]["mean"] < x_no[2]["mean"]
    verdict = _verdict([df["outcome"], dx["outcome"]], _one_seed(df, dx))
    if not mono and verdict.startswith("holds"):
        verdict = "does not hold (not monotonic over the periods)"
    figure = (
        f"no MFF, T = 60 / 40 / 20 s: F̄ {_means(f_no)}; RMS x {_means(x_no)} mm. T = 20 against 60 s: F̄ "
        f"{_diff_text(df, '').replace('MFF better', 'falling').replace('MFF worse', 'rising')}; RMS x "
        f"{_diff_text(dx, 'mm').replace('MFF better', 'growing').replace('MFF worse', 'shrinking')}"
    )
    return Judgement(verdict, figure, compared)


#: the pairs of periods "flat" compares (every pair: the range over the periods)
_PERIOD_PAIRS = ((0, 1), (0, 2), (1, 2))


def _log(st: dict[str, Any] | None) -> list[float]:
    return [math.log(v) for v in values_of(st) if v > 0]


def _equivalent_outcome(e: dict[str, Any]) -> str:
    """An equivalence test read for a claim of equality: equivalent is 'better', beyond the margin 'worse'."""
    outcome = str(e["outcome"])
    return {"negligible": "better", "less": "worse", "greater": "worse"}.get(outcome, outcome)


def _e2_mff_flat(cells: dict[str, Any]) -> Judgement:
    f_on, x_on, compared, missing = _e2_trend(cells, "mff")
    if missing:
        return missing
    eq_f = [equivalent(values_of(f_on[j]), values_of(f_on[i]), FLAT_FBAR) for i, j in _PERIOD_PAIRS]
    eq_x = [equivalent(_log(x_on[j]), _log(x_on[i]), math.log(FLAT_X_RATIO)) for i, j in _PERIOD_PAIRS]
    verdict = _verdict([_equivalent_outcome(e) for e in eq_f + eq_x], _one_seed(*eq_f, *eq_x))
    periods = [k.removeprefix("e2_T") for k in E2_KEYS]

    def pairs(eq: list[dict[str, Any]]) -> str:
        return "; ".join(
            f"T = {periods[j]} against {periods[i]} s: {_equivalence_text(e)}"
            for (i, j), e in zip(_PERIOD_PAIRS, eq, strict=True)
        )

    figure = (
        f"MFF, T = 60 / 40 / 20 s: F̄ {_means(f_on)} ({pairs(eq_f)}); RMS x {_means(x_on)} mm (log RMS x, {pairs(eq_x)})"
    )
    return Judgement(verdict, figure, compared)


def _e2_mff_matches_still(cells: dict[str, Any]) -> Judgement:
    compared = (*((k, "mff") for k in E2_KEYS), ("e2_still", "still"))
    still = _cond(cells, "e2_still", "still")
    if not still:
        return _not_run("still-camera run", compared)
    if _e2_not_run(cells, "mff"):
        return _not_run(_ALL_PERIODS.format("with"), compared)
    f_on, f_still = _e2_stats(cells, "mff", "fbar_steady"), still.get("fbar_steady")
    if _no_mean([*f_on, f_still]):
        whole = (
            f"these runs have F̄ over the whole run only, acquisition included (still camera "
            f"{format_stat(still.get('fbar'))}, MFF at T = 60 / 40 / 20 s {_means(_e2_stats(cells, 'mff', 'fbar'))}): "
            "the acquisition weighs more in the shorter still run"
        )
        return Judgement("not measured", whole, compared, why=NOT_YET.format(NOT_YET_ANALYSED["fbar_steady"]))
    eq = [equivalent(values_of(s), values_of(f_still), STILL_FBAR) for s in f_on]
    outcomes = [_equivalent_outcome(e) for e in eq]
    figure = (
        f"F̄ over the steady window: still camera {format_ci(f_still)}; MFF at T = 60 / 40 / 20 s {_means(f_on)}; "
        + "; ".join(_equivalence_text(e) for e in eq)
    )
    return Judgement(_verdict(outcomes, _one_seed(*eq)), figure, compared)


#: the columns of Table 3's "MFF better": (column, label, unit, minimum effect, higher is better)
_T3_REQUIRED = (("fbar", "F̄", "", MIN_FBAR, True), ("x", "RMS x", "mm", MIN_MM, False))
_T3_NOT_WORSE = (
    ("y", "RMS y", "mm", MIN_MM),
    ("z", "RMS z", "mm", MIN_MM),
    ("eps1", "RMS ε1", "", MIN_EPS),
    ("eps2", "RMS ε2", "", MIN_EPS),
    ("eps3", "RMS ε3", "", MIN_EPS),
)


def _e2_mff_better(cells: dict[str, Any]) -> Judgement:
    compared = tuple((k, v) for k in E2_KEYS for v in ("mff", "no_mff"))
    if _e2_not_run(cells, "mff") or _e2_not_run(cells, "no_mff"):
        return _not_run("E2 runs with and without MFF at every period", compared)
    outcomes, ds, texts = [], [], []
    for k in E2_KEYS:
        on, off = _cond(cells, k, "mff"), _cond(cells, k, "no_mff")
        parts = []
        for col, label, unit, minimum, higher in _T3_REQUIRED:
            d = better(on.get(col), off.get(col), minimum, higher=higher)
            outcomes.append(d["outcome"])
            ds.append(d)
            parts.append(
                f"{label} {format_stat(on.get(col))} against {format_stat(off.get(col))}, {_diff_text(d, unit)}"
            )
        worse = []
        for col, label, _unit, minimum in _T3_NOT_WORSE:
            d = better(on.get(col), off.get(col), minimum)
            ds.append(d)
            if d["outcome"] == "worse":
                outcomes.append("worse")
                worse.append(label)
            elif d["outcome"] == "missing":
                outcomes.append("missing")
        parts.append("no other error worse" if not worse else f"worse with MFF: {', '.join(worse)}")
        texts.append(f"T = {k.removeprefix('e2_T')} s: " + "; ".join(parts))
    return Judgement(_verdict(outcomes, _one_seed(*ds)), ". ".join(texts), compared)


# --- E3 --------------------------------------------------------------------------------------------------------
def _e3_lags_less(cells: dict[str, Any]) -> Judgement:
    on, off, compared, not_run = _pair(cells, "e3")
    if not_run:
        return not_run
    hits = [int(sum(values_of(c.get("lag_x_at_limit")))) for c in (on, off)]
    runs = [len(values_of(c.get("lag_x_at_limit"))) for c in (on, off)]
    limit = (
        f"lag at the {LAG_SEARCH_S:g} s search limit (not a lag: left out) in {hits[0]} of {runs[0]} runs with MFF, "
        f"{hits[1]} of {runs[1]} without"
    )
    if not any(runs):
        return Judgement("not measured", "no lag figure in these runs", compared)
    if not values_of(on.get("lag_x_valid_s")) or not values_of(off.get("lag_x_valid_s")):
        d: dict[str, Any] = {"outcome": "invalid", "test": "no valid lag"}
    else:
        d = better(on.get("lag_x_valid_s"), off.get("lag_x_valid_s"), MIN_LAG_S)
    label = "lag of the hand (x, the sideways swing)"
    figure = f"{_pair_text(label, on.get('lag_x_valid_s'), off.get('lag_x_valid_s'), 's', d)}; {limit}"
    return Judgement(_verdict([d["outcome"]], _one_seed(d)), figure, compared)


#: E3's other axes, over the turn (the RMS while the desired pose moves: the hand's convergence before it is not
#: what the claim is about)
_E3_OTHER = (
    ("y_moving", "RMS y during the turn", "mm", MIN_MM),
    ("z_moving", "RMS z during the turn", "mm", MIN_MM),
    ("eps1_moving", "RMS ε1 during the turn", "", MIN_EPS),
    ("eps3_moving", "RMS ε3 during the turn", "", MIN_EPS),
)


def _e3_other_axes_less(cells: dict[str, Any]) -> Judgement:
    on, off, compared, not_run = _pair(cells, "e3")
    if not_run:
        return not_run
    if not any(values_of(c.get(col)) for c in (on, off) for col, *_ in _E3_OTHER):
        figures = ", ".join(NOT_YET_ANALYSED[c] for c, *_ in _E3_OTHER)
        return Judgement("not measured", "these runs have the RMS over the whole run only", compared,
                         why=NOT_YET.format(figures))  # fmt: skip
    outcomes, texts, ds = [], [], []
    for col, label, unit, minimum in _E3_OTHER:
        d = better(on.get(col), off.get(col), minimum)
        outcomes.append(d["outcome"])
        ds.append(d)
        texts.append(_pair_text(label, on.get(col), off.get(col), unit, d))
    return Judgement(_verdict(outcomes, _one_seed(*ds)), "; ".join(texts), compared)


# --- the claims ------------------------------------------------------------------------------------------------
def _t3_smallest() -> dict[str, float]:
    """The smallest differences with and without MFF in the paper's Table 3: F̄ gain, position, non-zero ε."""
    t3 = _paper.TABLE3
    gain = min(t3[(T, True)][0] - t3[(T, False)][0] for T, _ in t3)
    pos = min(t3[(T, False)][i] - t3[(T, True)][i] for T, _ in t3 for i in (1, 2, 3))
    eps = [abs(t3[(T, False)][i] - t3[(T, True)][i]) for T, _ in t3 for i in (4, 5, 6)]
    return {"fbar": round(gain, 4), "mm": round(pos, 2), "eps": round(min(e for e in eps if e > 1e-9), 4)}


_SMALL = _t3_smallest()
_E1 = _paper.E1_SETTLING_S
_GAIN_S = round(min(_E1["no_mff"] - _E1["mff_position"], _E1["no_mff"] - _E1["mff_orientation"]), 2)
_DEG = round(2 * math.degrees(math.asin(MIN_EPS)), 2)
#: claim id -> the minimum effect with its reason (printed in the claims' table)
MIN_EFFECT = {
    "settling": f"{MIN_SETTLING_S:g} s: a fifth of the smallest settling gain the paper reports for MFF "
    f"({_GAIN_S:g} s)",
    "exits": f"{MIN_BAND_EXITS:g} band exit (one excursion from the band after reaching it) and "
    f"{MIN_OSCILLATION_S:g} s "
    "of oscillation (as the settling times)",
    "fbar": f"F̄ {MIN_FBAR:g}: under a tenth of the smallest F̄ gain of MFF in the paper's Table 3 ({_SMALL['fbar']:g})",
    "mm": f"{MIN_MM:g} mm: about a tenth of the smallest position difference with and without MFF in the paper's "
    f"Table 3 ({_SMALL['mm']:g} mm)",
    "eps": f"ε {MIN_EPS:g} (about {_DEG:g}° of rotation): about a tenth of the smallest non-zero orientation "
    f"difference in the paper's Table 3 ({_SMALL['eps']:g})",
    "lag": f"{MIN_LAG_S:g} s: a few camera frames, within which the cross-correlation (frame by frame) does not "
    "tell lags apart",
}

CLAIMS: dict[str, Claim] = {
    "e1_settles_faster": Claim(
        "E1: with MFF the hand settles faster (position and orientation)",
        "settling time: the hand's error stays within the settling band until the end (a run that never settles is "
        "censored at the run's duration)",
        f"Gehan rank test, one-sided, MFF earlier by the minimum effect at p <= {ALPHA} (with three seeds each: "
        "every MFF run earlier than every run without)",
        MIN_EFFECT["settling"],
        "results/e1_hand_pose.png",
        _e1_settles_faster,
    ),
    "e1_oscillates_less": Claim(
        "E1: with MFF the hand oscillates less",
        "band exits after the hand's position error first enters the settling band, and the oscillation's duration "
        "(first entry to the last return into the band)",
        f"Gehan rank test, one-sided, fewer exits and a shorter oscillation with MFF at p <= {ALPHA}",
        MIN_EFFECT["exits"],
        "results/e1_hand_pose.png",
        _e1_oscillates_less,
    ),
    "e2_no_mff_degrades": Claim(
        "E2: without MFF F̄ falls and the errors grow as T shrinks",
        "F̄ and RMS x (the axis the goal moves along), without MFF, at T = 60, 40, 20 s",
        "F̄ lower and RMS x higher at T = 20 s than at 60 s (95 % CI of the difference excluding 0, the "
        "difference at least the minimum effect), the means monotonic over the periods",
        f"{MIN_EFFECT['fbar']}; {MIN_EFFECT['mm']}",
        E2_PLOT,
        _e2_no_mff_degrades,
    ),
    "e2_mff_flat": Claim(
        "E2: with MFF F̄ and the errors stay flat as T shrinks",
        "F̄ and RMS x with MFF at T = 60, 40, 20 s",
        f"between every two periods F̄ equivalent within ± {FLAT_FBAR} and RMS x within a factor {FLAT_X_RATIO} "
        "(TOST, 90 % CI of the difference; of the difference of the logarithms for RMS x)",
        "the margins themselves: the paper's own Table 3 with MFF stays within them",
        E2_PLOT,
        _e2_mff_flat,
    ),
    "e2_mff_better": Claim(
        "E2 (Table 3): with MFF better than without at every period",
        "F̄ and the RMS errors x, y, z, ε1, ε2, ε3 with and without MFF at T = 60, 40, 20 s",
        "at every period F̄ higher and RMS x lower with MFF (95 % CI of the difference excluding 0, the "
        "difference at least the minimum effect) and no other RMS error worse by the same test",
        f"{MIN_EFFECT['fbar']}; {MIN_EFFECT['mm']}; {MIN_EFFECT['eps']}",
        E2_PLOT,
        _e2_mff_better,
    ),
    "e2_mff_matches_still": Claim(
        "E2: with MFF F̄ matches the still camera's",
        "F̄ over matching windows after acquisition (the steady window, the second half of each run), with MFF at "
        "each T and with the still camera",
        f"equivalent within ± {STILL_FBAR} at every T (TOST, 90 % CI of the difference)",
        f"the margin {STILL_FBAR}: the paper's own F̄ with MFF is within it of its still camera's",
        E2_PLOT,
        _e2_mff_matches_still,
    ),
    "e3_lags_less": Claim(
        "E3: with MFF the hand lags less behind the turning target",
        f"lag of the hand's x behind the goal by cross-correlation over 0 to {LAG_SEARCH_S:g} s, during the turn; "
        "a lag at the search limit is not a lag (left out, counted)",
        "lower with MFF (95 % CI of the difference excluding 0, the difference at least the minimum effect)",
        MIN_EFFECT["lag"],
        "results/e3_turn.png",
        _e3_lags_less,
    ),
    "e3_other_axes_less": Claim(
        "E3: with MFF the other axes deviate less",
        "RMS y, z, ε1, ε3 during the turn (from when the desired hand pose starts to move: the hand's convergence "
        "on the still target before it is left out)",
        "every one lower with MFF (95 % CI of the difference excluding 0, the difference at least the minimum effect)",
        f"{MIN_EFFECT['mm']}; {MIN_EFFECT['eps']}",
        "results/e3_turn.png",
        _e3_other_axes_less,
    ),
}
#: every claim's id, in the claims table's order
CLAIM_IDS = tuple(CLAIMS)
#: the claims the paper's own numbers can be run through (it gives no E1 oscillation count nor any E3 figure)
PAPER_DATA_CLAIMS = ("e1_settles_faster", "e2_no_mff_degrades", "e2_mff_flat", "e2_mff_better", "e2_mff_matches_still")


def claims_for(cells: dict[str, Any], preset: str) -> dict[str, Any]:
    """The paper's claims, judged on one preset's summary (``cells``: key -> variant -> column -> stat)."""
    return {claim_id: _claim(claim_id, preset, c.judge(cells), cells) for claim_id, c in CLAIMS.items()}


def _one(val: float) -> dict[str, Any]:
    return {"n": 1, "missing": 0, "mean": val, "std": None, "ci95": None, "values": [val]}


def paper_cells(paper: dict[str, Any]) -> dict[str, Any]:
    """The paper's numbers (runs.paper_numbers) as one preset's summary of one 'seed': Table 3, E1's settling
    times and the still camera's F̄. The paper does not state the window of its F̄: its Table 3 values stand for
    the steady window's."""
    t3 = paper["table3"]
    cells: dict[str, Any] = {k: {v: {c: _one(x) for c, x in t3[k][v].items()} for v in t3[k]} for k in t3}
    for k in t3:
        for v in t3[k]:
            cells[k][v]["fbar_steady"] = _one(t3[k][v]["fbar"])
    e1 = paper["e1_settling_s"]
    cells["e1"] = {
        "no_mff": {"settling_position_s": _one(e1["no_mff"]), "settling_orientation_s": _one(e1["no_mff"])},
        "mff": {"settling_position_s": _one(e1["mff_position"]), "settling_orientation_s": _one(e1["mff_orientation"])},
    }
    cells["e2_still"] = {"still": {"fbar_steady": _one(paper["still_fbar"]), "fbar": _one(paper["still_fbar"])}}
    return cells


def paper_claims(paper: dict[str, Any]) -> dict[str, Any]:
    """The same code on the paper's own numbers (one 'seed'): the verdict of each claim they can be run through."""
    got = claims_for(paper_cells(paper), "paper_table3")
    return {k: got[k]["verdict"] for k in PAPER_DATA_CLAIMS}


def claims(summary: dict[str, Any], experiments: dict[str, list[str]] | None = None) -> dict[str, Any]:
    """Every preset's claims; a claim of an experiment a preset cannot run (``experiments``: preset -> the ones
    it runs, reproduce.PRESET_EXPERIMENTS) is "not applicable" and left out of the count."""
    out = {}
    for preset, cells in summary.items():
        out[preset] = claims_for(cells, preset)
        allowed = (experiments or {}).get(preset)
        for claim_id, c in out[preset].items():
            if allowed is not None and claim_id.split("_")[0] not in allowed:
                out[preset][claim_id] = {
                    "claim": c["claim"],
                    "verdict": NOT_APPLICABLE,
                    "figure": f"the preset {preset} runs only {', '.join(e.upper() for e in allowed)}",
                    "metric": c["metric"],
                    "threshold": c["threshold"],
                    "min_effect": c["min_effect"],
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
