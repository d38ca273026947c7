"""The statistics of the results documents (vs_analysis.statistics): a condition's mean and sample std over its
seeds, when two means differ beyond their spread, the straight-line fit of the time estimate."""

from __future__ import annotations

import math

import pytest

from vs_analysis.statistics import format_stat, less, line_fit, stat


def _st(mean, std, n=3):
    return {"n": n, "mean": mean, "std": std, "missing": 0}


def test_less_needs_a_resolved_difference():
    assert less(_st(4.0, 0.1), _st(5.0, 0.1)) == "less"
    assert less(_st(6.0, 0.1), _st(5.0, 0.1)) == "greater"
    assert less(_st(4.9, 0.5), _st(5.0, 0.5)) == "within spread"
    assert less(_st(4.9, None, 1), _st(5.0, None, 1)) == "less"  # one seed: the sign
    assert less(None, _st(5.0, 0.1)) == "missing"


def test_stat_is_the_mean_and_sample_std_of_the_runs_with_the_figure():
    got = stat([1.0, 2.0, 4.0, None, math.nan], 3)
    assert got == {"n": 3, "missing": 2, "mean": 2.333, "std": round(math.sqrt(7 / 3), 3)}  # ddof 1
    assert stat([5.0], 2) == {"n": 1, "missing": 0, "mean": 5.0, "std": None}  # one value: no spread
    assert stat([None, None], 2) == {"n": 0, "missing": 2, "mean": None, "std": None}
    assert format_stat(got) == f"2.333 ± {round(math.sqrt(7 / 3), 3)}"
    assert format_stat(stat([5.0], 2)) == "5.0" and format_stat(None) == "—" and format_stat(stat([], 1)) == "—"


def test_line_fit_recovers_a_line_and_is_least_squares():
    a, b = line_fit([(1.0, 5.0), (2.0, 7.0), (4.0, 11.0)])  # y = 3 + 2 x
    assert a == pytest.approx(3.0) and b == pytest.approx(2.0)
    a, b = line_fit([(0.0, 0.0), (1.0, 2.0), (2.0, 1.0)])  # the least-squares line through noisy points
    assert a == pytest.approx(0.5) and b == pytest.approx(0.5)
