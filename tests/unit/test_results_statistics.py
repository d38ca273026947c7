"""The statistics of the results documents (vs_analysis.statistics): a condition's mean, sample std and 95 %
confidence interval over its seeds, Student's t, the comparisons the claims make (Welch's interval with a minimum
effect, the equivalence test, Gehan's rank test on censored times), the straight-line fit of the time estimate."""

from __future__ import annotations

import math

import pytest

from vs_analysis.statistics import (
    ALPHA,
    band_oscillation,
    ci95,
    compare_censored,
    compare_means,
    equivalent,
    format_ci,
    format_stat,
    gehan_p,
    line_fit,
    observations,
    stat,
    t_cdf,
    t_quantile,
    values_of,
    window_mean,
)


@pytest.mark.parametrize(
    ("df", "q975"), [(1, 12.7062), (2, 4.3027), (3, 3.1824), (4, 2.7764), (9, 2.2622), (30, 2.0423), (math.inf, 1.96)]
)
def test_t_quantiles_are_the_tables(df, q975):
    assert t_quantile(0.975, df) == pytest.approx(q975, abs=1e-4)
    assert t_quantile(0.025, df) == pytest.approx(-q975, abs=1e-4)
    assert t_cdf(q975, df) == pytest.approx(0.975, abs=1e-5)
    assert t_cdf(0.0, df) == pytest.approx(0.5)


def test_stat_is_the_mean_sample_std_and_interval_of_the_runs_with_the_figure():
    got = stat([1.0, 2.0, 4.0, None, math.nan], 3)
    half = 4.302653 * math.sqrt(7 / 3) / math.sqrt(3)
    assert got["n"] == 3 and got["missing"] == 2 and got["mean"] == 2.333
    assert got["std"] == round(math.sqrt(7 / 3), 3)  # ddof 1
    assert got["ci95"] == pytest.approx([7 / 3 - half, 7 / 3 + half], abs=1e-3)
    assert got["values"] == [1.0, 2.0, 4.0, None, None]
    assert values_of(got) == [1.0, 2.0, 4.0]
    one = stat([5.0], 2)
    assert one["std"] is None and one["ci95"] is None and ci95([5.0]) is None  # one value: no spread
    assert stat([None, None], 2)["mean"] is None
    assert format_stat(got) == f"2.333 ± {round(math.sqrt(7 / 3), 3)}"
    assert format_ci(got, "s").startswith("2.333 ± 1.528 s (95 % CI ")
    assert format_stat(one) == "5.0" and format_stat(None) == "—" and format_stat(stat([], 1)) == "—"


def test_compare_means_needs_a_resolved_difference_of_at_least_the_minimum_effect():
    assert compare_means([3.9, 4.0, 4.1], [4.9, 5.0, 5.1], 0.5)["outcome"] == "less"
    assert compare_means([5.9, 6.0, 6.1], [4.9, 5.0, 5.1], 0.5)["outcome"] == "greater"
    # resolved, but a tenth of the minimum effect: negligible, not 'less'
    small = compare_means([4.89, 4.9, 4.91], [4.99, 5.0, 5.01], 1.0)
    assert small["outcome"] == "negligible" and small["diff"] == pytest.approx(-0.1)
    assert small["ci"][0] > -1.0 and small["ci"][1] < 0  # the interval excludes 0 and lies inside ± 1
    assert compare_means([4.0, 4.9, 5.8], [4.9, 5.0, 5.1], 0.5)["outcome"] == "within spread"
    # resolved but the difference below the minimum effect, the interval reaching beyond it: not resolved
    assert compare_means([4.0, 4.3, 4.6], [4.99, 5.0, 5.01], 1.0)["outcome"] == "within spread"
    one = compare_means([4.9], [5.0], 0.05)
    assert one["outcome"] == "less" and one["one_seed"]  # one seed: the sign and size
    assert compare_means([4.99], [5.0], 0.05)["outcome"] == "negligible"
    assert compare_means([], [5.0], 0.05)["outcome"] == "missing"


def test_welch_interval_is_the_textbook_one():
    """a = 1, 2, 3 against b = 4, 6, 8: d = -4, se = sqrt(1/3 + 4/3), df = 2.94 (Welch-Satterthwaite)."""
    got = compare_means([1.0, 2.0, 3.0], [4.0, 6.0, 8.0], 0.5)
    se = math.sqrt(1 / 3 + 4 / 3)
    df = se**4 / ((1 / 3) ** 2 / 2 + (4 / 3) ** 2 / 2)
    half = t_quantile(0.975, df) * se
    assert got["ci"] == pytest.approx([-4 - half, -4 + half], rel=1e-3)
    assert t_quantile(0.975, 3) < t_quantile(0.975, df) < t_quantile(0.975, 2)  # 2.94 degrees of freedom


def test_equivalence_is_two_one_sided_tests_within_the_margin():
    assert equivalent([0.900, 0.901, 0.902], [0.903, 0.904, 0.905], 0.01)["outcome"] == "negligible"
    assert equivalent([0.900, 0.901, 0.902], [0.930, 0.931, 0.932], 0.01)["outcome"] == "less"
    assert equivalent([0.88, 0.90, 0.92], [0.90, 0.91, 0.92], 0.01)["outcome"] == "within spread"
    assert equivalent([0.9032], [0.9126], 0.01)["outcome"] == "negligible"  # one seed: within the margin


def test_gehan_exact_p_of_three_against_three():
    """3 against 3: 20 assignments; complete separation is the most extreme, p = 1/20."""
    early, late = observations([1.0, 2.0, 3.0], 40.0), observations([5.0, 6.0, 7.0], 40.0)
    assert gehan_p(early, late) == pytest.approx(1 / 20)
    assert gehan_p(late, early) == pytest.approx(1.0)
    # censored at the run's end: later than every time seen, so still complete separation
    assert gehan_p(early, observations([None, None, 7.0], 40.0)) == pytest.approx(1 / 20)
    # nothing is known of two runs censored at the same time: ties
    assert gehan_p(observations([None], 40.0), observations([None], 40.0)) == pytest.approx(1.0)


def test_gehan_normal_approximation_agrees_with_the_exact_test():
    a = observations([float(i) for i in range(11)], None)
    b = observations([float(i) + 4.5 for i in range(11)], None)
    exact = gehan_p(a[:8], b[:8])
    import vs_analysis.statistics as st

    saved = st.EXACT_MAX
    st.EXACT_MAX = 0
    try:
        approx = gehan_p(a[:8], b[:8])
    finally:
        st.EXACT_MAX = saved
    assert exact == pytest.approx(approx, abs=0.02)
    assert gehan_p(a, b) < ALPHA  # 11 against 11 (705432 assignments): the approximation


def test_compare_censored_reads_never_as_later_than_the_run():
    mff, without = observations([4.0, 4.5, 5.0], 40.0), observations([None, None, 9.0], 40.0)
    got = compare_censored(mff, without, 2.0)
    assert got["outcome"] == "less" and got["events"] == [3, 3, 1, 3] and got["p_less"] == 0.05
    assert compare_censored(observations([None] * 3, 40.0), without, 2.0)["outcome"] == "greater"
    assert compare_censored(observations([39.0, 39.0, 39.0], 40.0), observations([None] * 3, 40.0), 2.0)["outcome"] == (
        "within spread"
    )  # 39 + 2 s against "after 40 s": undecided
    one = compare_censored(observations([20.0], None), observations([30.0], None), 2.0)
    assert one["outcome"] == "less" and one["one_seed"] and one["diff"] == -10.0
    assert compare_censored([], without, 2.0)["outcome"] == "missing"


def test_line_fit_recovers_a_line_and_is_least_squares():
    a, b = line_fit([(1.0, 5.0), (2.0, 7.0), (4.0, 11.0)])  # y = 3 + 2 x
    assert a == pytest.approx(3.0) and b == pytest.approx(2.0)
    a, b = line_fit([(0.0, 0.0), (1.0, 2.0), (2.0, 1.0)])  # the least-squares line through noisy points
    assert a == pytest.approx(0.5) and b == pytest.approx(0.5)


def test_band_oscillation_counts_the_exits_after_the_first_entry():
    """E1's oscillation as the claims read it: in at 1 s, out at 2 s and 4 s, back for good at 5 s."""
    t = [0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0]
    err = [[9.0], [1.0], [7.0], [2.0], [-8.0], [0.5], [0.2]]
    got = band_oscillation(t, err, [5.0])
    assert got == {"first_entry_s": 1.0, "band_exits": 2, "duration_s": 4.0, "amplitude": 8.0}
    # a step response that enters once and stays: no oscillation
    assert band_oscillation(t, [[9.0], [4.0], [3.0], [2.0], [1.0], [0.5], [0.2]], [5.0])["band_exits"] == 0
    # leaves and never comes back: the oscillation lasts to the end
    assert band_oscillation(t, [[9.0], [1.0], [7.0], [8.0], [9.0], [9.0], [9.0]], [5.0])["duration_s"] == 5.0
    # every component must be inside; never inside: no figure
    assert band_oscillation(t[:2], [[1.0, 9.0], [1.0, 9.0]], [5.0, 5.0])["band_exits"] is None


def test_window_mean_is_the_mean_after_the_start():
    assert window_mean([0.0, 1.0, 2.0, 3.0], [0.0, 0.2, 0.9, 0.8], 2.0) == pytest.approx(0.85)
    assert window_mean([0.0, 1.0], [0.5, 0.5], 2.0) is None
