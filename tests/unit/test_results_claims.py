"""The paper's claims judged by code (vs_analysis.claims): the verdicts on synthetic summaries (censored settling,
minimum effects, lags at the search limit, windowed F̄, Table 3's "MFF better at every period"), the same code on
the paper's own numbers, the causes (each cites an existing benchmark with
provenance, the paper GA's gated on the measured invalid estimates and quoting its benchmark's counts), and the
absolute errors against the paper's."""

from __future__ import annotations

import json

import pytest

from vs_analysis import claims as cl
from vs_analysis import paths, prose
from vs_analysis import runs as rn
from vs_analysis import template as tp
from vs_analysis.statistics import stat


def _st(mean, std, n=3):
    """A stat of n runs with this mean and (about) this spread: the values mean - std, mean, mean + std (n = 3)."""
    if n == 1 or not std:
        vals = [mean] * n
    else:
        vals = [mean - std, mean, mean + std] if n == 3 else [mean - std, mean + std] * (n // 2) + [mean] * (n % 2)
    return stat(vals, 6)


def test_paper_claims_hold_on_the_papers_own_numbers():
    """Every claim the paper's numbers can be run through holds on them (one 'seed': by the sign and size of each
    difference against the minimum effect); E1's oscillation and E3 have no figure in the paper."""
    got = cl.paper_claims(rn.paper_numbers())
    assert got == {k: "holds (one seed)" for k in cl.PAPER_DATA_CLAIMS}
    assert set(cl.CLAIM_IDS) - set(got) == {"e1_oscillates_less", "e3_lags_less", "e3_other_axes_less"}


def test_every_claim_states_its_metric_threshold_and_minimum_effect():
    for c in cl.CLAIMS.values():
        assert c.metric and c.threshold and c.min_effect
        assert any(ch.isdigit() for ch in c.min_effect), c.text  # a number with its unit and reason
    row = cl.claims_for(_cells(0.5), "p")["e3_other_axes_less"]
    assert {"metric", "threshold", "min_effect"} <= set(row)


def test_the_minimum_effects_are_below_the_papers_own_differences():
    """A minimum effect the paper's own differences did not pass would make its claims unreadable."""
    t3 = rn.paper_numbers()["table3"]
    for k in rn.E2_KEYS:
        on, off = t3[k]["mff"], t3[k]["no_mff"]
        assert on["fbar"] - off["fbar"] >= 10 * cl.MIN_FBAR
        assert min(off[c] - on[c] for c in "xyz") >= 10 * cl.MIN_MM * 0.99
    e1 = rn.paper_numbers()["e1_settling_s"]
    assert e1["no_mff"] - e1["mff_position"] >= 5 * cl.MIN_SETTLING_S


def _cells(e3_lag_mff, invalid_pct=None):
    """One preset's summary cells: E1 settles faster with MFF, E2 as the paper's Table 3, E3's lag as given."""
    inv = {} if invalid_pct is None else {"invalid_pct": _st(invalid_pct, 0.0)}
    no_hit = {"lag_x_at_limit": _st(0.0, 0.0)}
    c = {
        "e1": {
            "mff": {
                "settling_position_s": _st(4.0, 0.1),
                "settling_orientation_s": _st(3.0, 0.1),
                "fbar": _st(1, 0),
                "duration_s": 40.0,
            }
            | inv,
            "no_mff": {"settling_position_s": _st(7.0, 0.1), "settling_orientation_s": _st(6.0, 0.1)}
            | inv
            | {"duration_s": 40.0},
        },
        "e3": {
            "mff": {"lag_x_valid_s": _st(e3_lag_mff, 0.01)} | no_hit | inv,
            "no_mff": {"lag_x_valid_s": _st(0.9, 0.01)} | no_hit | inv,
        },
    }
    for k, (f_no, x_no) in zip(rn.E2_KEYS, ((0.84, 74.0), (0.78, 80.0), (0.72, 96.0)), strict=True):
        others = {
            c: _st(v, v / 100) for c, v in (("y", 3.0), ("z", 2.0), ("eps1", 1e-3), ("eps2", 1e-3), ("eps3", 1e-3))
        }
        c[k] = {
            "no_mff": {"fbar": _st(f_no, 0.001), "x": _st(x_no, 1.0)} | others | inv,
            "mff": {"fbar": _st(0.905, 0.001), "fbar_steady": _st(0.91, 0.001), "x": _st(50.0, 1.0)} | others | inv,
        }
    c["e2_still"] = {"still": {"fbar": _st(0.85, 0.001), "fbar_steady": _st(0.911, 0.001)}}
    return c


def test_claims_verdicts_and_causes():
    cells = _cells
    good = cl.claims_for(cells(0.5), "p")
    assert good["e1_settles_faster"]["verdict"] == "holds"
    assert good["e2_no_mff_degrades"]["verdict"] == "holds"
    assert good["e2_mff_flat"]["verdict"] == "holds"
    assert good["e2_mff_better"]["verdict"] == "holds"
    assert good["e2_mff_matches_still"]["verdict"] == "holds"
    assert good["e3_lags_less"]["verdict"] == "holds" and "cause" not in good["e3_lags_less"]
    assert good["e1_oscillates_less"]["verdict"] == "not measured"
    assert "hand_error.oscillation.band_exits" in good["e1_oscillates_less"]["cause"]
    bad = cl.claims_for(cells(1.1), "p")
    assert bad["e3_lags_less"]["verdict"] == "does not hold"
    assert bad["e3_lags_less"]["cause"] == cl.NOT_ISOLATED and bad["e3_lags_less"]["evidence"] is None
    no_still = cells(1.1)
    del no_still["e2_still"]
    assert cl.claims_for(no_still, "p")["e2_mff_matches_still"]["cause"] == cl.NOT_RUN
    # the feed-forward benchmark ran the suite's GA: its causes are the suite preset's; the paper preset's
    # failures cite the fresh-GA benchmark (its recognition fails without servo or motion)
    suite = cl.claims_for(cells(1.1), "suite")
    assert suite["e3_lags_less"]["evidence"] == "benchmarks/results/bench_feedforward.json"
    paper = cl.claims_for(cells(1.1, invalid_pct=100.0), "paper")
    assert paper["e3_lags_less"]["evidence"] == "benchmarks/results/bench_fresh_ga_start.json"
    assert paper["e3_lags_less"]["cause"].startswith(prose.PAPER_GA_CAUSE[0])
    assert cl.fresh_ga_counts() in paper["e3_lags_less"]["cause"]  # the counts, read from the benchmark
    assert "100.0 % of the frames" in paper["e3_lags_less"]["cause"]
    # one seed: a claim that holds (by the sign) has no cause either
    one = {
        k: {
            v: {c: _st(st["mean"], None, 1) if isinstance(st, dict) else st for c, st in cols.items()}
            for v, cols in vs.items()
        }
        for k, vs in cells(0.5).items()
    }
    got = cl.claims_for(one, "p")
    assert got["e2_mff_better"]["verdict"] == "holds (one seed)"
    assert all("cause" not in c for c in got.values() if c["verdict"].startswith("holds"))


def test_the_paper_ga_cause_is_gated_on_the_measured_invalid_estimates():
    """PAPER_GA_CAUSE ("does not find the marker") is named only where the compared runs' recognition failed
    often (GA_FAILS_INVALID_PCT); otherwise, or without the figure, the cause is not isolated."""
    high = cl.claims_for(_cells(1.1, invalid_pct=cl.GA_FAILS_INVALID_PCT), "paper")["e3_lags_less"]
    assert high["cause"].startswith(prose.PAPER_GA_CAUSE[0]) and high["evidence"] == prose.PAPER_GA_CAUSE[1]
    low = cl.claims_for(_cells(1.1, invalid_pct=5.0), "paper")["e3_lags_less"]
    assert low["verdict"] == "does not hold"
    assert low["cause"].startswith(cl.NOT_ISOLATED) and "5.0 %" in low["cause"] and low["evidence"] is None
    assert prose.PAPER_GA_CAUSE[0] not in low["cause"]
    none = cl.claims_for(_cells(1.1), "paper")["e3_lags_less"]
    assert none["cause"] == cl.NOT_ISOLATED and none["evidence"] is None
    # one compared condition below the threshold is enough to withhold it
    mixed = _cells(1.1, invalid_pct=90.0)
    mixed["e3"]["mff"]["invalid_pct"] = _st(3.0, 0.0)
    assert cl.claims_for(mixed, "paper")["e3_lags_less"]["cause"].startswith(cl.NOT_ISOLATED)


def _never(n=3):
    return stat([None] * n, 2)


def test_runs_that_never_settle_do_not_settle_faster():
    """Every seed ran and none settled, with or without MFF: 'does not hold', with the counts, not 'not measured'."""
    cells = _cells(0.5, invalid_pct=100.0)
    for v in ("mff", "no_mff"):
        cells["e1"][v] |= {"settling_position_s": _never(), "settling_orientation_s": _never()}
    got = cl.claims_for(cells, "paper")["e1_settles_faster"]
    assert got["verdict"] == "does not hold"
    assert "settling position: settled in 0 of 3 runs with MFF, 0 of 3 without" in got["figure"]
    assert "cannot settle faster" in got["figure"]
    assert got["cause"].startswith(prose.PAPER_GA_CAUSE[0])


def _settling(cells, on, off):
    cells["e1"]["mff"]["settling_position_s"] = stat(on, 2)
    cells["e1"]["no_mff"]["settling_position_s"] = stat(off, 2)
    return cl.claims_for(cells, "p")["e1_settles_faster"]


def test_a_run_that_never_settles_is_censored_not_missing():
    """3 of 3 settling with MFF against 1 of 3 without (settling later) holds: the two that never settled count
    as settling after the run's end (a rank test), not as missing runs that leave the claim unresolved."""
    got = _settling(_cells(0.5), [4.0, 4.5, 5.0], [None, None, 9.0])
    assert got["verdict"] == "holds", got["figure"]
    assert "settled in 3 of 3 runs with MFF" in got["figure"] and "1 of 3 without" in got["figure"]
    assert "Gehan one-sided p = 0.05" in got["figure"]
    # the one run without MFF that settled did so within the minimum effect of an MFF run: not resolved
    assert _settling(_cells(0.5), [4.0, 4.5, 5.0], [None, None, 6.0])["verdict"].startswith("not resolved")
    # MFF settling later than without, every run: does not hold
    assert _settling(_cells(0.5), [9.0, 9.5, 10.0], [4.0, 4.5, 5.0])["verdict"] == "does not hold"
    # every run settled and the difference is within the minimum effect: a difference that does not matter
    close = _settling(_cells(0.5), [5.0, 5.1, 5.2], [5.1, 5.2, 5.3])
    assert close["verdict"].startswith("does not hold (a difference below the minimum effect")


def test_oscillation_is_band_exits_and_duration_when_the_runs_have_them():
    cells = _cells(0.5)
    e1 = cells["e1"]
    e1["mff"] |= {"band_exits": stat([0.0, 0.0, 1.0], 1), "oscillation_s": stat([0.0, 0.0, 1.0], 2)}
    e1["no_mff"] |= {"band_exits": stat([4.0, 5.0, 6.0], 1), "oscillation_s": stat([18.0, 20.0, 22.0], 2)}
    assert cl.claims_for(cells, "p")["e1_oscillates_less"]["verdict"] == "holds"
    e1["no_mff"] |= {"band_exits": stat([0.0, 1.0, 0.0], 1), "oscillation_s": stat([0.0, 1.0, 0.0], 2)}
    assert not cl.claims_for(cells, "p")["e1_oscillates_less"]["verdict"].startswith("holds")
    # without the figures (these results): not measured, naming them, and the overshoot is not taken for it
    bare = _cells(0.5)
    bare["e1"]["mff"]["overshoot_mm"] = _st(1.5, 0.1)
    got = cl.claims_for(bare, "p")["e1_oscillates_less"]
    assert got["verdict"] == "not measured" and "overshoot" in got["figure"]
    assert "which their analysis predates" in got["cause"]


def test_f_bar_matches_the_still_camera_over_the_steady_window_by_equivalence():
    cells = _cells(0.5)
    assert cl.claims_for(cells, "p")["e2_mff_matches_still"]["verdict"] == "holds"  # steady F̄ 0.91 vs 0.911
    cells["e2_still"]["still"]["fbar_steady"] = _st(0.93, 0.001)  # 0.02 apart: beyond the margin
    assert cl.claims_for(cells, "p")["e2_mff_matches_still"]["verdict"] == "does not hold"
    cells["e2_still"]["still"]["fbar_steady"] = _st(0.911, 0.02)  # the spread too wide to show equivalence
    assert cl.claims_for(cells, "p")["e2_mff_matches_still"]["verdict"].startswith("not resolved")
    # whole-run F̄ only (acquisition included): not measured, naming the figure it needs
    for k in rn.E2_KEYS:
        del cells[k]["mff"]["fbar_steady"]
    got = cl.claims_for(cells, "p")["e2_mff_matches_still"]
    assert got["verdict"] == "not measured" and "fitness_mean_steady" in got["cause"]


def test_table3_mff_better_at_every_period():
    cells = _cells(0.5)
    assert cl.claims_for(cells, "p")["e2_mff_better"]["verdict"] == "holds"
    cells["e2_T20"]["mff"]["y"] = _st(9.0, 0.1)
    cells["e2_T20"]["no_mff"]["y"] = _st(5.0, 0.1)
    got = cl.claims_for(cells, "p")["e2_mff_better"]
    assert got["verdict"] == "does not hold" and "worse with MFF: RMS y" in got["figure"]
    cells = _cells(0.5)
    cells["e2_T60"]["mff"]["fbar"] = _st(0.842, 0.001)  # F̄ gain 0.002: below the minimum effect
    assert cl.claims_for(cells, "p")["e2_mff_better"]["verdict"].startswith("does not hold (a difference below")


def test_a_lag_at_the_search_limit_is_not_a_lag():
    """The E3 lags at the cross-correlation's limit are left out and counted; none left: not resolved."""
    cells = _cells(0.5)
    cells["e3"]["mff"]["lag_x_at_limit"] = stat([1.0, 0.0, 0.0], 2)
    cells["e3"]["mff"]["lag_x_valid_s"] = stat([None, 0.5, 0.52], 2)
    got = cl.claims_for(cells, "p")["e3_lags_less"]
    assert got["verdict"] == "holds" and "in 1 of 3 runs with MFF, 0 of 3 without" in got["figure"]
    cells["e3"]["mff"]["lag_x_at_limit"] = stat([1.0, 1.0, 1.0], 2)
    cells["e3"]["mff"]["lag_x_valid_s"] = stat([None, None, None], 2)
    got = cl.claims_for(cells, "p")["e3_lags_less"]["verdict"]
    assert got.startswith("not resolved (a compared condition has no valid figure")
    fig = {"tracking_lag_s": {"x": 2.9667}, "timing": {"sim_duration_s": 90.0, "frames": 2700}}
    assert rn.column_value(fig, "lag_x_at_limit") == 1.0 and rn.column_value(fig, "lag_x_valid_s") is None
    fig["tracking_lag_s"]["x"] = 2.9333  # one frame inside the search
    assert rn.column_value(fig, "lag_x_at_limit") == 0.0 and rn.column_value(fig, "lag_x_valid_s") == 2.9333


def test_the_lag_search_limit_is_the_analysis_s():
    import inspect

    from vs_analysis import metrics

    assert inspect.signature(metrics.tracking_lag).parameters["max_lag_s"].default == rn.LAG_SEARCH_S


def test_other_axes_need_a_difference_that_matters():
    """Differences of a tenth of a millimetre are not 'deviating less', however well resolved."""
    cells = _cells(0.5)
    for v, base in (("mff", 1.6), ("no_mff", 1.7)):
        cells["e3"][v] |= {c: _st(base, 0.01) for c in ("y_moving", "z_moving")} | {
            c: _st(base / 1e3, 1e-5) for c in ("eps1_moving", "eps3_moving")
        }
    got = cl.claims_for(cells, "p")["e3_other_axes_less"]
    assert got["verdict"].startswith("does not hold (a difference below the minimum effect"), got["figure"]
    for v, base in (("mff", 2.0), ("no_mff", 5.0)):
        cells["e3"][v] |= {c: _st(base, 0.1) for c in ("y_moving", "z_moving")} | {
            c: _st(base / 1e3, 1e-5) for c in ("eps1_moving", "eps3_moving")
        }
    assert cl.claims_for(cells, "p")["e3_other_axes_less"]["verdict"] == "holds"


def test_every_cause_cites_an_existing_benchmark_with_provenance():
    causes = [(c, p, te) for c, by_preset in prose.CAUSES.items() for p, te in by_preset.items()]
    for claim, preset, (text, evidence) in [*causes, ("*", "paper", prose.PAPER_GA_CAUSE)]:
        assert text and not tp.numbers_in(text), (claim, preset)
        assert evidence is not None
        doc = json.loads((paths.REPO / evidence).read_text())
        assert "git_commit" in doc["provenance"], evidence


def test_absolute_errors_against_the_paper_are_computed_per_preset():
    """The discussion's comparison with Table 3 is generated: a preset with larger errors is not called smaller."""
    t3 = rn.paper_numbers()["table3"]
    cols = [c for c, _ in cl.ERROR_COLUMNS]

    def preset(scale):
        return {k: {v: {c: _st(t3[k][v][c] * scale, 0.0) for c in cols} for v in ("no_mff", "mff")} for k in rn.E2_KEYS}

    mixed = preset(0.5)
    mixed["e2_T20"]["mff"]["y"] = _st(t3["e2_T20"]["mff"]["y"] * 2, 0.0)
    got = cl.errors_vs_paper({"summary": {"paper": preset(4.0), "suite": mixed, "x": {}}, "paper": {"table3": t3}})
    assert "are larger in every condition for x, y, z, ε1, ε2, ε3" in got["paper"]
    assert "smaller" not in got["paper"]
    assert "smaller in every condition for x, z, ε1, ε2, ε3" in got["suite"]
    assert "smaller in some conditions and larger or equal in others for y" in got["suite"]
    assert "no E2 run" in got["x"]
    template = paths.TEMPLATE.read_text()
    assert "{{errors_vs_paper.P}}" in template and "errors are smaller than the paper's" not in template


def test_the_paper_ga_cause_quotes_its_benchmark_s_counts(tmp_path):
    near = [0.05, 0.05, 0.08, 0.1, 0.1, 0.1]
    configs = {c: {"ga_preset": "paper"} for c in prose.FRESH_GA_QUOTED}
    configs["paper_start_near"]["start_around_truth"] = near
    configs["paper_start_near2"]["start_around_truth"] = [2 * h for h in near]
    configs["paper_start_near4"]["start_around_truth"] = [4 * h for h in near]
    summary = {c: {"valid_within_horizon": k, "runs": 32} for k, c in enumerate(prose.FRESH_GA_QUOTED)}
    doc = {"provenance": {"git_commit": "a" * 40}, "figures": {"generations": 300, "configs": configs}}
    path = tmp_path / "fresh.json"
    path.write_text(json.dumps(doc | {"figures": doc["figures"] | {"summary": summary}}))
    text = cl.fresh_ga_counts(path)
    assert "within 300 generations: from a random population over the whole box: 0 of 32; first population " in text
    assert (
        "round the true pose: 1 of 32; round it, 2 times as wide: 2 of 32; round it, 4 times as wide: 3 of 32" in text
    )
    assert "± 50 mm in x and y, ± 80 mm in z, ± 0.1 in each quaternion component" in text
    del summary["paper_one_gene"]
    path.write_text(json.dumps(doc | {"figures": doc["figures"] | {"summary": summary}}))
    with pytest.raises(KeyError, match="no runs of paper_one_gene"):
        cl.fresh_ga_counts(path)


def test_the_fresh_ga_benchmark_still_shows_what_the_paper_ga_cause_says():
    """PAPER_GA_CAUSE's words against bench_fresh_ga_start.json: the paper GA rarely acquires from the whole box,
    mostly with its first population round the true pose, less the wider that is; a weaker selection or a one-gene
    mutation does not free it."""
    s = json.loads((paths.REPO / prose.PAPER_GA_CAUSE[1]).read_text())["figures"]["summary"]
    valid = {c: s[c]["valid_within_horizon"] / s[c]["runs"] for c in prose.FRESH_GA_QUOTED}
    assert valid["paper"] < 0.25 < 0.5 < valid["paper_start_near"]  # "rarely" / "in most starts"
    assert valid["paper_start_near"] > valid["paper_start_near2"] > valid["paper_start_near4"]  # "the wider ..."
    assert max(valid["paper_low_pressure"], valid["paper_one_gene"]) < 0.25  # "neither ... frees them"


def test_only_a_paper_preset_s_unisolated_cause_quotes_the_invalid_share():
    cells = _cells(1.1, invalid_pct=40.0)
    assert all("invalid estimates" not in c.get("cause", "") for c in cl.claims_for(cells, "suite").values())
    start = cl.claims_for(cells, "paper_start")
    failing = [c for c in start.values() if c.get("cause", "").startswith(cl.NOT_ISOLATED)]
    assert failing and all("invalid estimates in 40.0 % of the frames" in c["cause"] for c in failing)


def test_flat_is_equivalence_between_every_two_periods():
    """F̄ within ± FLAT_FBAR and RMS x within a factor FLAT_X_RATIO between every two periods (TOST)."""
    cells = _cells(0.5)
    assert cl.claims_for(cells, "p")["e2_mff_flat"]["verdict"] == "holds"
    cells["e2_T20"]["mff"]["x"] = _st(70.0, 1.0)  # 1.4 times T = 60 s
    assert cl.claims_for(cells, "p")["e2_mff_flat"]["verdict"] == "does not hold"
    cells["e2_T20"]["mff"]["x"] = _st(52.0, 20.0)  # the spread too wide to show it flat or not
    assert cl.claims_for(cells, "p")["e2_mff_flat"]["verdict"].startswith("not resolved")
