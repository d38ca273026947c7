"""The statistics of the results documents, pure maths: a condition's mean and sample standard deviation over its
seeds (a ``stat``: n, missing, mean, std), whether two conditions' means differ beyond their spread, the same for
settling times (where a run that never settled has no figure), a straight-line fit, and a stat as the documents
print it.

Two means differ when they differ by more than ``RESOLVE_SE`` standard errors of the difference; with one seed
on either side, by the sign alone."""

from __future__ import annotations

import math
from typing import Any

RESOLVE_SE = 2.0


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


def format_stat(st: dict[str, Any] | None) -> str:
    """``mean ± std`` (``mean`` alone without a spread), "—" without a mean."""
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


def runs_of(st: dict[str, Any] | None) -> int:
    """The runs a stat counts: those with the figure and those without."""
    return 0 if not st else int(st.get("n", 0)) + int(st.get("missing", 0))


def settles_less(on: dict[str, Any] | None, off: dict[str, Any] | None) -> str:
    """:func:`less` for settling times, where a run that never settled has no figure (the stat's ``missing``):
    with MFF never settling it cannot settle faster ('greater', also when neither settles); every MFF run settled
    and none without: 'less'; both settled in every run: the means compared; otherwise 'within spread'."""
    if not runs_of(on) or not runs_of(off):
        return "missing"
    assert on is not None and off is not None
    if not on["missing"] and not off["missing"]:
        return less(on, off)
    if on["n"] == 0:
        return "greater"
    if off["n"] == 0 and not on["missing"]:
        return "less"
    return "within spread"


def line_fit(points: list[tuple[float, float]]) -> tuple[float, float]:
    """The least-squares line y = a + b x through ``points`` (x, y): (a, b). Needs two distinct x."""
    n = len(points)
    mx, my = sum(x for x, _ in points) / n, sum(y for _, y in points) / n
    b = sum((x - mx) * (y - my) for x, y in points) / sum((x - mx) ** 2 for x, _ in points)
    return my - b * mx, b
