"""The paper's claims judged by code (vs_analysis.claims): the verdicts on synthetic summaries, the thresholds
that make the paper's own claims hold on its Table 3, the causes (each cites an existing benchmark with
provenance, the paper GA's gated on the measured invalid estimates and quoting its benchmark's counts), and the
absolute errors against the paper's."""

from __future__ import annotations

import json

import pytest

from vs_analysis import claims as cl
from vs_analysis import paths, prose
from vs_analysis import runs as rn
from vs_analysis import template as tp
from vs_analysis.statistics import settles_less


def _st(mean, std, n=3):
    return {"n": n, "mean": mean, "std": std, "missing": 0}


def test_paper_claims_hold_on_the_papers_own_table3():
    assert cl.paper_claims(rn.paper_numbers()) == {"e2_no_mff_degrades": "holds (one seed)", "e2_mff_flat": "holds"}


def _cells(e3_lag_mff, invalid_pct=None):
    """One preset's summary cells: E1 settles faster with MFF, E2 as the paper's Table 3, E3's lag as given."""
    inv = {} if invalid_pct is None else {"invalid_pct": _st(invalid_pct, 0.0)}
    c = {
        "e1": {
            "mff": {
                "settling_position_s": _st(4.0, 0.1),
                "settling_orientation_s": _st(3.0, 0.1),
                "fbar": _st(1, 0),
            }
            | inv,
            "no_mff": {"settling_position_s": _st(6.0, 0.1), "settling_orientation_s": _st(5.0, 0.1)} | inv,
        },
        "e3": {
            "mff": {"lag_x_s": _st(e3_lag_mff, 0.01)} | inv,
            "no_mff": {"lag_x_s": _st(0.9, 0.01)} | inv,
        },
    }
    for k, (f_no, x_no) in zip(rn.E2_KEYS, ((0.84, 74.0), (0.78, 80.0), (0.72, 96.0)), strict=True):
        c[k] = {
            "no_mff": {"fbar": _st(f_no, 0.001), "x": _st(x_no, 1.0)} | inv,
            "mff": {"fbar": _st(0.905, 0.001), "x": _st(50.0, 1.0)} | inv,
        }
    return c


def test_claims_verdicts_and_causes():
    cells = _cells
    good = cl.claims_for(cells(0.5), "p", still=_st(0.906, 0.001))
    assert good["e1_settles_faster"]["verdict"] == "holds"
    assert good["e2_no_mff_degrades"]["verdict"] == "holds"
    assert good["e2_mff_flat"]["verdict"] == "holds"
    assert good["e2_mff_matches_still"]["verdict"] == "holds"
    assert good["e3_lags_less"]["verdict"] == "holds" and "cause" not in good["e3_lags_less"]
    assert good["e1_oscillates_less"]["verdict"] == "not measured"
    bad = cl.claims_for(cells(1.1), "p")
    assert bad["e3_lags_less"]["verdict"] == "does not hold"
    assert bad["e3_lags_less"]["cause"] == cl.NOT_ISOLATED and bad["e3_lags_less"]["evidence"] is None
    assert bad["e2_mff_matches_still"]["verdict"] == "not measured"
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
        k: {v: {c: _st(st["mean"], None, 1) for c, st in cols.items()} for v, cols in vs.items()}
        for k, vs in cells(0.5).items()
    }
    assert all("cause" not in c for c in cl.claims_for(one, "p").values() if c["verdict"].startswith("holds"))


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
    return {"n": 0, "mean": None, "std": None, "missing": n}


def test_runs_that_never_settle_do_not_settle_faster():
    """Every seed ran and none settled, with or without MFF: 'does not hold', with the counts, not 'not measured'."""
    cells = _cells(0.5, invalid_pct=100.0)
    for v in ("mff", "no_mff"):
        cells["e1"][v] |= {"settling_position_s": _never(), "settling_orientation_s": _never()}
    got = cl.claims_for(cells, "paper")["e1_settles_faster"]
    assert got["verdict"] == "does not hold"
    assert "settling position: settled in 0 of 3 runs with MFF, 0 of 3 without" in got["figure"]
    assert got["cause"].startswith(prose.PAPER_GA_CAUSE[0])
    assert settles_less(_never(), _never()) == "greater"
    assert settles_less(_never(), _st(6.0, 0.1)) == "greater"  # only without MFF settles
    assert settles_less(_st(4.0, 0.1), _never()) == "less"  # every MFF run settled, none without
    assert settles_less(_st(4.0, 0.1, n=2) | {"missing": 1}, _never()) == "within spread"
    assert settles_less(_st(4.0, 0.1), _st(6.0, 0.1)) == "less"
    assert settles_less(None, _never()) == "missing"
    part = _st(4.0, 0.1, n=2) | {"missing": 1}
    assert cl._settling_figure("settling position", part, _never()) == (
        "settling position: settled in 2 of 3 runs with MFF (4.0 ± 0.1 s), 0 of 3 without"
    )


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
