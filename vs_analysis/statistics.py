"""The statistics of the results documents, pure maths (no scipy): a condition's mean, sample standard deviation
and 95 % confidence interval of the mean over its seeds (a ``stat``: n, missing, mean, std, ci95 and the runs'
values), the comparisons the claims make, a straight-line fit, and a stat as the documents print it.

The comparisons (each returns a :func:`difference` dict: the outcome, the difference and how it was judged):

* :func:`compare_means`: the difference of two means a − b with its 95 % confidence interval (Welch: Student's t
  with the Welch–Satterthwaite degrees of freedom). ``less`` when the interval lies below 0 and the difference is
  at least the minimum effect; ``greater`` the same the other way; ``negligible`` when the interval lies within ±
  the minimum effect (a difference too small to matter, resolved); otherwise ``within spread``. With one value
  on either side there is no interval: the sign and size of the difference decide (``one_seed``).
* :func:`compare_censored`: times where a run may have no figure because the event never happened within the
  run (a hand that never settled: a censored observation, longer than the run, not a missing one). A one-sided
  Gehan rank test (the Mann-Whitney test with censored values; exact over every assignment of the runs to the
  two groups up to ``EXACT_MAX`` assignments, the normal approximation beyond) of "a is lower than b by at least
  the minimum effect": ``less`` at p <= ``ALPHA``; ``greater`` when b is lower than a at p <= ``ALPHA``.
* :func:`equivalent`: two one-sided tests (TOST) at ``ALPHA``: the 90 % interval of a − b within ± the margin.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from typing import Any

#: the one-sided level of every test: a claim is resolved at p <= ALPHA (two-sided 95 % intervals)
ALPHA = 0.05
#: exact permutation distribution up to this many assignments of the runs, the normal approximation beyond
EXACT_MAX = 200_000


# --- Student's t -----------------------------------------------------------------------------------------------
def _betacf(a: float, b: float, x: float) -> float:
    """The continued fraction of the regularised incomplete beta function (modified Lentz)."""
    tiny, eps = 1e-300, 3e-16
    qab, qap, qam = a + b, a + 1.0, a - 1.0
    c, d = 1.0, 1.0 - qab * x / qap
    d = 1.0 / (d if abs(d) > tiny else tiny)
    h = d
    for m in range(1, 400):
        m2 = 2 * m
        aa = m * (b - m) * x / ((qam + m2) * (a + m2))
        d = 1.0 + aa * d
        d = 1.0 / (d if abs(d) > tiny else tiny)
        c = 1.0 + aa / c if abs(1.0 + aa / c) > tiny else tiny
        h *= d * c
        aa = -(a + m) * (qab + m) * x / ((a + m2) * (qap + m2))
        d = 1.0 + aa * d
        d = 1.0 / (d if abs(d) > tiny else tiny)
        c = 1.0 + aa / c if abs(1.0 + aa / c) > tiny else tiny
        delta = d * c
        h *= delta
        if abs(delta - 1.0) < eps:
            break
    return h


def _betainc(a: float, b: float, x: float) -> float:
    """The regularised incomplete beta function I_x(a, b)."""
    if x <= 0.0:
        return 0.0
    if x >= 1.0:
        return 1.0
    lbeta = math.lgamma(a + b) - math.lgamma(a) - math.lgamma(b)
    front = math.exp(lbeta + a * math.log(x) + b * math.log1p(-x))
    if x < (a + 1.0) / (a + b + 2.0):
        return front * _betacf(a, b, x) / a
    return 1.0 - front * _betacf(b, a, 1.0 - x) / b


def t_cdf(t: float, df: float) -> float:
    """P(T <= t) for Student's t with ``df`` degrees of freedom (df = inf: the normal distribution)."""
    if math.isinf(df):
        return 0.5 * (1.0 + math.erf(t / math.sqrt(2.0)))
    tail = 0.5 * _betainc(df / 2.0, 0.5, df / (df + t * t))
    return 1.0 - tail if t > 0 else tail


def t_quantile(p: float, df: float) -> float:
    """The ``p`` quantile of Student's t with ``df`` degrees of freedom (bisection on :func:`t_cdf`)."""
    if not 0.0 < p < 1.0:
        raise ValueError(f"p must be in (0, 1), not {p}")
    if p < 0.5:
        return -t_quantile(1.0 - p, df)
    lo, hi = 0.0, 1.0
    while t_cdf(hi, df) < p:
        hi *= 2.0
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if t_cdf(mid, df) < p:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


# --- a condition's stat ----------------------------------------------------------------------------------------
def _finite(values: Sequence[float | None]) -> list[float]:
    return [x for x in values if x is not None and math.isfinite(x)]


def _mean_std(v: list[float]) -> tuple[float, float | None]:
    mean = sum(v) / len(v)
    return mean, (math.sqrt(sum((x - mean) ** 2 for x in v) / (len(v) - 1)) if len(v) > 1 else None)


def ci95(values: Sequence[float | None]) -> tuple[float, float] | None:
    """The 95 % confidence interval of the mean (Student's t, n − 1 degrees of freedom); None below two values."""
    v = _finite(values)
    if len(v) < 2:
        return None
    mean, std = _mean_std(v)
    assert std is not None
    half = t_quantile(0.975, len(v) - 1) * std / math.sqrt(len(v))
    return mean - half, mean + half


def stat(values: list[float | None], digits: int) -> dict[str, Any]:
    """n, mean, sample standard deviation (ddof 1; None for one value) and the 95 % confidence interval of the
    mean rounded to ``digits``; ``missing`` counts the runs without the figure (e.g. never settled); ``values``:
    each run's value (None: without the figure), in the runs' order, for the rank tests."""
    v = _finite(values)
    out: dict[str, Any] = {
        "n": len(v),
        "missing": len(values) - len(v),
        "values": [None if x is None or not math.isfinite(x) else round(x, 6) for x in values],
    }
    if not v:
        return out | {"mean": None, "std": None, "ci95": None}
    mean, std = _mean_std(v)
    ci = ci95(v)
    return out | {
        "mean": round(mean, digits),
        "std": None if std is None else round(std, digits),
        "ci95": None if ci is None else [round(ci[0], digits), round(ci[1], digits)],
    }


def values_of(st: dict[str, Any] | None) -> list[float]:
    """The runs' values of a stat that have the figure (a stat without ``values``: its mean, when n is 1)."""
    if not st:
        return []
    if "values" in st:
        return _finite(st["values"])
    return [float(st["mean"])] if st.get("mean") is not None and st.get("n") == 1 else []


def number(x: float) -> str:
    """A stored (rounded) number as the claims' sentences print it: as Python prints it, without exponent
    notation (the tables print the stored number itself: the number check reads them against results.json)."""
    s = str(x)
    return s if "e" not in s else f"{x:.12f}".rstrip("0").rstrip(".")


def format_stat(st: dict[str, Any] | None) -> str:
    """``mean ± std`` (``mean`` alone without a spread), "—" without a mean."""
    if not st or st.get("mean") is None:
        return "—"
    return f"{st['mean']}" + (f" ± {st['std']}" if st.get("std") is not None else "")


def format_ci(st: dict[str, Any] | None, unit: str = "") -> str:
    """``mean ± std unit (95 % CI lo to hi)``: :func:`format_stat` with the confidence interval when it has one,
    the numbers without exponent notation."""
    if not st or st.get("mean") is None:
        return "—"
    u = f" {unit}" if unit else ""
    s = number(st["mean"]) + (f" ± {number(st['std'])}" if st.get("std") is not None else "") + u
    if st and st.get("ci95"):
        s += f" (95 % CI {number(st['ci95'][0])} to {number(st['ci95'][1])})"
    return s


def runs_of(st: dict[str, Any] | None) -> int:
    """The runs a stat counts: those with the figure and those without."""
    return 0 if not st else int(st.get("n", 0)) + int(st.get("missing", 0))


# --- comparisons -----------------------------------------------------------------------------------------------
def difference(
    outcome: str,
    test: str,
    diff: float | None = None,
    ci: Sequence[float] | None = None,
    extra: dict[str, Any] | None = None,
) -> dict[str, Any]:
    """A comparison's result: ``outcome`` (less, greater, negligible, within spread, missing), the ``test`` that
    decided it, the difference a − b and its interval (rounded for the documents), and ``extra`` figures."""
    out: dict[str, Any] = {"outcome": outcome, "test": test}
    if diff is not None:
        out["diff"] = _round(diff)
    if ci is not None:
        out["ci"] = [_round(ci[0]), _round(ci[1])]
    return out | (extra or {})


def _round(x: float) -> float:
    """Four significant digits (the documents' precision for a difference)."""
    return 0.0 if x == 0 or not math.isfinite(x) else round(x, 3 - int(math.floor(math.log10(abs(x)))))


def welch(a: list[float], b: list[float], level: float = 0.95) -> tuple[float, tuple[float, float]]:
    """The difference of the means a − b and its ``level`` confidence interval (Welch's t). Needs two values
    on each side."""
    ma, sa = _mean_std(a)
    mb, sb = _mean_std(b)
    assert sa is not None and sb is not None
    va, vb = sa * sa / len(a), sb * sb / len(b)
    d, se = ma - mb, math.sqrt(va + vb)
    if se == 0.0:
        return d, (d, d)
    df = (va + vb) ** 2 / (va * va / (len(a) - 1) + vb * vb / (len(b) - 1))
    half = t_quantile(0.5 + level / 2.0, df) * se
    return d, (d - half, d + half)


def compare_means(a: list[float], b: list[float], min_effect: float) -> dict[str, Any]:
    """a against b (lower is 'less'), resolved by the 95 % interval of a − b and sized by ``min_effect``."""
    if not a or not b:
        return difference("missing", "no values")
    if len(a) < 2 or len(b) < 2:
        d = sum(a) / len(a) - sum(b) / len(b)
        outcome = "less" if d <= -min_effect else "greater" if d >= min_effect else "negligible"
        return difference(outcome, "one seed: the sign and size of the difference", d, extra={"one_seed": True})
    d, (lo, hi) = welch(a, b)
    if hi < 0 and d <= -min_effect:
        outcome = "less"
    elif lo > 0 and d >= min_effect:
        outcome = "greater"
    elif -min_effect < lo and hi < min_effect:
        outcome = "negligible"
    else:
        outcome = "within spread"
    return difference(outcome, "Welch 95 % CI", d, (lo, hi))


def equivalent(a: list[float], b: list[float], margin: float) -> dict[str, Any]:
    """Whether a and b are equal within ± ``margin`` (TOST at ALPHA: the 90 % interval of a − b inside it):
    outcome ``negligible`` (equivalent), ``greater`` / ``less`` (the interval wholly beyond the margin), or
    ``within spread``."""
    if not a or not b:
        return difference("missing", "no values")
    if len(a) < 2 or len(b) < 2:
        d = sum(a) / len(a) - sum(b) / len(b)
        outcome = "negligible" if abs(d) <= margin else "greater" if d > 0 else "less"
        return difference(outcome, "one seed: the size of the difference", d, extra={"one_seed": True})
    d, (lo, hi) = welch(a, b, level=1.0 - 2.0 * ALPHA)
    if -margin <= lo and hi <= margin:
        outcome = "negligible"
    elif lo > margin:
        outcome = "greater"
    elif hi < -margin:
        outcome = "less"
    else:
        outcome = "within spread"
    return difference(outcome, "TOST, 90 % CI", d, (lo, hi))


#: an observation of a time that may be censored: (time, censored); censored: the event came later than ``time``
Observation = tuple[float, bool]


def _score(x: Observation, y: Observation) -> int:
    """Gehan's score: +1 when x is certainly earlier than y, -1 when certainly later, 0 when undecided."""
    (tx, cx), (ty, cy) = x, y
    if not cx and ((not cy and tx < ty) or (cy and tx <= ty)):
        return 1
    if not cy and ((not cx and ty < tx) or (cx and ty <= tx)):
        return -1
    return 0


def gehan_p(a: list[Observation], b: list[Observation]) -> float:
    """One-sided p of Gehan's test that a's times are earlier than b's: the share of the assignments of the
    pooled runs to groups of a's size whose score is at least the observed one (exact up to EXACT_MAX
    assignments, else the normal approximation of Mantel's form)."""
    pooled = a + b
    h = [sum(_score(x, y) for y in pooled) for x in pooled]
    observed = sum(h[: len(a)])
    n, total = len(a), len(pooled)
    if math.comb(total, n) <= EXACT_MAX:
        sums = [sum(c) for c in itertools.combinations(h, n)]
        return sum(s >= observed for s in sums) / len(sums)
    var = n * len(b) / (total * (total - 1)) * sum(x * x for x in h)
    return 0.5 if var == 0 else 0.5 * math.erfc(observed / math.sqrt(2.0 * var))


def observations(values: Sequence[float | None], censored_at: float | None) -> list[Observation]:
    """A condition's times as observations: None (never happened within the run) is censored at the run's
    duration ``censored_at`` (unknown: later than any time, math.inf)."""
    end = math.inf if censored_at is None else censored_at
    return [(end, True) if x is None or not math.isfinite(x) else (float(x), False) for x in values]


def compare_censored(
    a: list[Observation], b: list[Observation], min_effect: float, alpha: float = ALPHA
) -> dict[str, Any]:
    """Censored times a against b: ``less`` when a is earlier than b by at least ``min_effect`` (Gehan, a
    shifted later by it, p <= alpha), ``greater`` when b is earlier than a (p <= alpha), otherwise ``within
    spread``; ``negligible`` when every run has the time and :func:`compare_means` finds the difference too small
    to matter. A never happening at all is ``greater``. One run on either side: the times themselves decide."""
    if not a or not b:
        return difference("missing", "no runs")
    seen_a, seen_b = [t for t, c in a if not c], [t for t, c in b if not c]
    counts: dict[str, Any] = {"events": [len(seen_a), len(a), len(seen_b), len(b)]}
    if not seen_a:
        return difference("greater", "none of the runs has the event", extra=counts)
    shifted = [(t + min_effect, c) for t, c in a]
    if len(a) < 2 or len(b) < 2:
        outcome, d = "within spread", None
        if len(a) == len(b) == 1:
            if seen_b:
                d = a[0][0] - b[0][0]
            if _score(shifted[0], b[0]) == 1:
                outcome = "less"
            elif _score(b[0], a[0]) == 1:
                outcome = "greater"
            elif seen_b:
                outcome = "negligible"
        return difference(outcome, "one seed: the times themselves", d, extra=counts | {"one_seed": True})
    p_less, p_greater = gehan_p(shifted, b), gehan_p(b, a)
    more: dict[str, Any] = counts | {"p_less": round(p_less, 4), "p_greater": round(p_greater, 4)}
    if p_less <= alpha + 1e-12:
        return difference("less", "Gehan rank test", extra=more)
    if p_greater <= alpha + 1e-12:
        return difference("greater", "Gehan rank test", extra=more)
    if len(seen_a) == len(a) and len(seen_b) == len(b):
        means = compare_means(seen_a, seen_b, min_effect)
        if means["outcome"] == "negligible":
            return means | more | {"test": "Gehan rank test; Welch 95 % CI within the minimum effect"}
    return difference("within spread", "Gehan rank test", extra=more)


# --- figures the claims read that the analysis (vs_analysis/metrics.py) does not record yet -----------------------
def band_oscillation(
    t: Sequence[float], err: Sequence[Sequence[float]], band: Sequence[float]
) -> dict[str, float | int | None]:
    """The oscillation of an error signal about its goal (E1's "oscillates less"), as runs.NOT_YET_ANALYSED names
    it: ``err`` rows (one per time of ``t``) against ``band`` (per column, inside when every |component| is within
    it). ``first_entry_s``: the first time inside (None: never); ``band_exits``: how often it leaves the band after
    that; ``duration_s``: from the first entry to the last return into the band (0 without an exit; to the end
    when it exits and does not come back); ``amplitude``: the largest |component| after the first entry (the
    signal's units). Every figure is None when the signal never enters the band."""
    inside = [all(abs(v) <= b for v, b in zip(row, band, strict=True)) for row in err]
    if not any(inside):
        return {"first_entry_s": None, "band_exits": None, "duration_s": None, "amplitude": None}
    first = inside.index(True)
    exits = [i for i in range(first + 1, len(inside)) if inside[i - 1] and not inside[i]]
    if not exits:
        duration = 0.0
    elif inside[-1]:
        back = max(i for i in range(first + 1, len(inside)) if not inside[i - 1] and inside[i])
        duration = t[back] - t[first]
    else:
        duration = t[-1] - t[first]
    return {
        "first_entry_s": t[first] - t[0],
        "band_exits": len(exits),
        "duration_s": duration,
        "amplitude": max(max(abs(v) for v in row) for row in err[first:]),
    }


def window_mean(t: Sequence[float], values: Sequence[float], start_s: float) -> float | None:
    """The mean of ``values`` at the times ``t`` >= ``start_s`` (e.g. F̄ over the steady window, the second half of
    the run, so that the acquisition's frames weigh alike in runs of different lengths); None without any."""
    inside = [v for x, v in zip(t, values, strict=True) if x >= start_s]
    return sum(inside) / len(inside) if inside else None


def line_fit(points: list[tuple[float, float]]) -> tuple[float, float]:
    """The least-squares line y = a + b x through ``points`` (x, y): (a, b). Needs two distinct x."""
    n = len(points)
    mx, my = sum(x for x, _ in points) / n, sum(y for _, y in points) / n
    b = sum((x - mx) * (y - my) for x, y in points) / sum((x - mx) ** 2 for x, _ in points)
    return my - b * mx, b
