"""docs/RESULTS.md is built from docs/results/results.json and states no number that file does not contain; the
discussion template has no literal numbers; README's results table is RESULTS.md's; the claims are computed
with documented thresholds (they make the paper's own claims hold on its Table 3); DEVIATIONS.md is generated
from benchmarks/results/deviations.json. (Issue #18, item 3: this is the consistency test of make test.)"""

from __future__ import annotations

import json

import pytest

from vs_analysis import results_doc as rd
from vs_interfaces import paper


@pytest.fixture(scope="module")
def results() -> dict:
    return json.loads(rd.RESULTS_JSON.read_text())


def test_results_json_derived_sections_are_up_to_date(results):
    """The summary, claims, commits and paper numbers in results.json are what the code computes from its runs."""
    again = rd.complete(results)
    for key in ("paper", "summary", "claims", "paper_claims", "commits", "thresholds", "timing_by_experiment"):
        assert results[key] == json.loads(json.dumps(again[key], default=float)), key


def test_results_md_is_what_results_json_builds(results):
    assert rd.RESULTS_MD.read_text() == rd.render(results), (
        "docs/RESULTS.md differs from what docs/results/results.json builds: run "
        "`.venv/bin/vs-run --reproduce --report-only` (and do not edit RESULTS.md by hand)"
    )


def test_results_md_states_no_number_results_json_lacks(results):
    foreign = rd.foreign_numbers(rd.RESULTS_MD.read_text(), [results])
    assert foreign == [], f"numbers in docs/RESULTS.md that results.json does not contain: {foreign}"


def test_the_number_check_catches_a_hand_typed_number(results):
    text = rd.RESULTS_MD.read_text() + "\nWith MFF the hand settles after 3.14159 s, 2718 frames.\n"
    assert rd.foreign_numbers(text, [results]) == ["3.14159", "2718"]
    # references, component names, code and links are not results
    assert rd.numbers_in("Eq. 19, Table 3, ε1, e2_T60, `abc123`, [x](results/e1-seed2.png), #13") == []


def test_template_states_no_literal_number():
    assert rd.template_literals(rd.TEMPLATE.read_text()) == []
    assert rd.template_literals("settles in {{summary.x:.2f}} s, not 4.3 s") == ["4.3"]


def test_readme_results_table_is_results_md_s():
    block = rd.extract_block(rd.RESULTS_MD.read_text())
    assert rd.extract_block(rd.README.read_text()) == block, (
        "README's results table differs from docs/RESULTS.md: run `.venv/bin/vs-run --reproduce --report-only`"
    )


def test_header_states_the_commits_and_dirty_runs(results):
    text = rd.RESULTS_MD.read_text()
    cm = results["commits"]
    if cm["one_clean_commit"]:
        assert "All" in text and "with a clean tree" in text
    else:
        assert "Not a reproduction at one clean commit" in text
        assert f"{cm['distinct']} commit(s), {cm['dirty_runs']} of them" in text
        # every table row of a condition with a dirty run is marked
        for p, keys in results["summary"].items():
            for key, variants in keys.items():
                for v, cell in variants.items():
                    if cell["dirty"]:
                        assert any(
                            f"| {p} | {rd.VARIANT_TEXT[v]} |" in line and "†" in line for line in text.splitlines()
                        ) or any(
                            f"| {rd.VARIANT_TEXT[v]} | {p} |" in line and "†" in line for line in text.splitlines()
                        )


def _st(mean, std, n=3):
    return {"n": n, "mean": mean, "std": std, "missing": 0}


def test_less_needs_a_resolved_difference():
    assert rd.less(_st(4.0, 0.1), _st(5.0, 0.1)) == "less"
    assert rd.less(_st(6.0, 0.1), _st(5.0, 0.1)) == "greater"
    assert rd.less(_st(4.9, 0.5), _st(5.0, 0.5)) == "within spread"
    assert rd.less(_st(4.9, None, 1), _st(5.0, None, 1)) == "less"  # one seed: the sign
    assert rd.less(None, _st(5.0, 0.1)) == "missing"


def test_paper_claims_hold_on_the_papers_own_table3():
    assert rd.paper_claims(rd.paper_numbers()) == {"e2_no_mff_degrades": "holds (one seed)", "e2_mff_flat": "holds"}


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
    for k, (f_no, x_no) in zip(rd.E2_KEYS, ((0.84, 74.0), (0.78, 80.0), (0.72, 96.0)), strict=True):
        c[k] = {
            "no_mff": {"fbar": _st(f_no, 0.001), "x": _st(x_no, 1.0)} | inv,
            "mff": {"fbar": _st(0.905, 0.001), "x": _st(50.0, 1.0)} | inv,
        }
    return c


def test_claims_verdicts_and_causes():
    cells = _cells
    good = rd.claims_for(cells(0.5), "p", still=_st(0.906, 0.001))
    assert good["e1_settles_faster"]["verdict"] == "holds"
    assert good["e2_no_mff_degrades"]["verdict"] == "holds"
    assert good["e2_mff_flat"]["verdict"] == "holds"
    assert good["e2_mff_matches_still"]["verdict"] == "holds"
    assert good["e3_lags_less"]["verdict"] == "holds" and "cause" not in good["e3_lags_less"]
    assert good["e1_oscillates_less"]["verdict"] == "not measured"
    bad = rd.claims_for(cells(1.1), "p")
    assert bad["e3_lags_less"]["verdict"] == "does not hold"
    assert bad["e3_lags_less"]["cause"] == rd.NOT_ISOLATED and bad["e3_lags_less"]["evidence"] is None
    assert bad["e2_mff_matches_still"]["verdict"] == "not measured"
    # the feed-forward benchmark ran the suite's GA: its causes are the suite preset's; the paper preset's
    # failures cite the fresh-GA benchmark (its recognition fails without servo or motion)
    suite = rd.claims_for(cells(1.1), "suite")
    assert suite["e3_lags_less"]["evidence"] == "benchmarks/results/bench_feedforward.json"
    paper = rd.claims_for(cells(1.1, invalid_pct=100.0), "paper")
    assert paper["e3_lags_less"]["evidence"] == "benchmarks/results/bench_fresh_ga_start.json"
    assert paper["e3_lags_less"]["cause"].startswith(rd.PAPER_GA_CAUSE[0])
    assert rd.fresh_ga_counts() in paper["e3_lags_less"]["cause"]  # the counts, read from the benchmark
    assert "100.0 % of the frames" in paper["e3_lags_less"]["cause"]
    # one seed: a claim that holds (by the sign) has no cause either
    one = {
        k: {v: {c: _st(st["mean"], None, 1) for c, st in cols.items()} for v, cols in vs.items()}
        for k, vs in cells(0.5).items()
    }
    assert all("cause" not in c for c in rd.claims_for(one, "p").values() if c["verdict"].startswith("holds"))


def test_the_paper_ga_cause_is_gated_on_the_measured_invalid_estimates():
    """PAPER_GA_CAUSE ("does not find the marker") is named only where the compared runs' recognition failed
    often (GA_FAILS_INVALID_PCT); otherwise, or without the figure, the cause is not isolated."""
    high = rd.claims_for(_cells(1.1, invalid_pct=rd.GA_FAILS_INVALID_PCT), "paper")["e3_lags_less"]
    assert high["cause"].startswith(rd.PAPER_GA_CAUSE[0]) and high["evidence"] == rd.PAPER_GA_CAUSE[1]
    low = rd.claims_for(_cells(1.1, invalid_pct=5.0), "paper")["e3_lags_less"]
    assert low["verdict"] == "does not hold"
    assert low["cause"].startswith(rd.NOT_ISOLATED) and "5.0 %" in low["cause"] and low["evidence"] is None
    assert rd.PAPER_GA_CAUSE[0] not in low["cause"]
    none = rd.claims_for(_cells(1.1), "paper")["e3_lags_less"]
    assert none["cause"] == rd.NOT_ISOLATED and none["evidence"] is None
    # one compared condition below the threshold is enough to withhold it
    mixed = _cells(1.1, invalid_pct=90.0)
    mixed["e3"]["mff"]["invalid_pct"] = _st(3.0, 0.0)
    assert rd.claims_for(mixed, "paper")["e3_lags_less"]["cause"].startswith(rd.NOT_ISOLATED)


def _never(n=3):
    return {"n": 0, "mean": None, "std": None, "missing": n}


def test_runs_that_never_settle_do_not_settle_faster():
    """Every seed ran and none settled, with or without MFF: 'does not hold', with the counts, not 'not measured'."""
    cells = _cells(0.5, invalid_pct=100.0)
    for v in ("mff", "no_mff"):
        cells["e1"][v] |= {"settling_position_s": _never(), "settling_orientation_s": _never()}
    got = rd.claims_for(cells, "paper")["e1_settles_faster"]
    assert got["verdict"] == "does not hold"
    assert "settling position: settled in 0 of 3 runs with MFF, 0 of 3 without" in got["figure"]
    assert got["cause"].startswith(rd.PAPER_GA_CAUSE[0])
    assert rd.settles_less(_never(), _never()) == "greater"
    assert rd.settles_less(_never(), _st(6.0, 0.1)) == "greater"  # only without MFF settles
    assert rd.settles_less(_st(4.0, 0.1), _never()) == "less"  # every MFF run settled, none without
    assert rd.settles_less(_st(4.0, 0.1, n=2) | {"missing": 1}, _never()) == "within spread"
    assert rd.settles_less(_st(4.0, 0.1), _st(6.0, 0.1)) == "less"
    assert rd.settles_less(None, _never()) == "missing"
    part = _st(4.0, 0.1, n=2) | {"missing": 1}
    assert rd._settling_figure("settling position", part, _never()) == (
        "settling position: settled in 2 of 3 runs with MFF (4.0 ± 0.1 s), 0 of 3 without"
    )


def test_every_cause_cites_an_existing_benchmark_with_provenance():
    causes = [(c, p, te) for c, by_preset in rd.CAUSES.items() for p, te in by_preset.items()]
    for claim, preset, (text, evidence) in [*causes, ("*", "paper", rd.PAPER_GA_CAUSE)]:
        assert text and not rd.numbers_in(text), (claim, preset)
        assert evidence is not None
        doc = json.loads((rd.REPO / evidence).read_text())
        assert "git_commit" in doc["provenance"], evidence


def test_paper_numbers_are_vs_interfaces_paper(results):
    for (T, mff), vals in paper.TABLE3.items():
        row = results["paper"]["table3"][f"e2_T{T}"]["mff" if mff else "no_mff"]
        assert [row[c] for c in ("fbar", "x", "y", "z", "eps1", "eps2", "eps3")] == list(vals)


def test_odd_runs_are_named():
    runs = [
        rd.normalise_run({"key": "e1", "seed": 1, "preset": "paper", "variant": "mff", "run": {"git_commit": "abc"}}),
        rd.normalise_run(
            {"key": "e1", "seed": 2, "preset": "paper", "variant": "mff", "run": {"git_commit": "abc-dirty"}}
        ),
    ]
    assert rd.odd_runs(runs, "abc") == ["paper/e1-mff-seed2"]
    assert rd.commits(runs)["one_clean_commit"] is False


def test_deviations_md_is_generated_from_its_json(tmp_path):
    out = rd.write_deviations(out=tmp_path / "DEVIATIONS.md")
    assert rd.DEVIATIONS_MD.read_text() == out.read_text(), "run `.venv/bin/python scripts/deviations.py --docs-only`"
    doc = json.loads(rd.DEVIATIONS_JSON.read_text())
    assert rd.foreign_numbers(out.read_text(), [doc]) == []
    assert rd.template_literals(rd.DEVIATIONS_TEMPLATE.read_text()) == []


def _run(preset, key, variant, seed, commit, wall=40.0, duration=20.0, **extra):
    k = seed * 0.01
    return extra | {
        "preset": preset,
        "key": key,
        "variant": variant,
        "seed": seed,
        "name": f"{preset}/{key}-{variant}-seed{seed}",
        "run": {"git_commit": commit, "duration": str(duration)},
        "fitness_mean": 0.9 + k,
        "hand_error": {
            "rms_whole": {c: 1.0 + k for c in ("x", "y", "z", "eps1", "eps2", "eps3")},
            "overshoot_position_mm": 2.0 + k,
        },
        "settling": {"position_s": 4.0 + k, "orientation_s": None},
        "tracking_lag_s": {"x": 0.5 + k},
        "estimates": {"invalid_fraction": 0.01},
        "recording": {"frames_without_estimate": 0, "frames_without_command": 1, "lost_total": 0},
        "timing": {"real_time_factor": 0.5},
        "wall_s": wall + 10 * seed,
        "warnings": [],
    }


def test_a_dirty_or_quick_set_is_marked_in_the_header_and_every_row():
    """What --allow-dirty and --quick produce: the header says so and every row of a dirty condition has †."""
    runs = [
        _run(p, key, v, 1, "a" * 40 + ("-dirty" if p == "suite" else ""), duration=20.0 if key == "e1" else 60.0)
        for p, variants in (("paper", ("no_mff", "mff")), ("suite", ("no_mff", "mff", "mff_ff")))
        for key in ("e1", *rd.E2_KEYS, "e3")
        for v in variants
    ]
    plan = {"runs": 81, "sim_s": 4470.0}
    results = rd.complete(
        {
            "runs": runs,
            "command": "vs-run --reproduce --quick --allow-dirty",
            "quick": True,
            "jobs": 2,
            "plan_full": plan,
        }
    )
    text = rd.render(results, template=rd.TEMPLATE.read_text())
    assert "Quick run (`--quick`): one seed per condition" in text
    assert "Not a reproduction at one clean commit" in text and "15 of them made with uncommitted changes" in text
    rows = [line for line in text.splitlines() if line.startswith("| suite")]
    assert rows and all("†" in line for line in rows)
    assert not any("†" in line for line in text.splitlines() if line.startswith("| paper |"))
    assert "### Preset paper" in text and "### Preset suite" in text  # the discussion, per preset
    assert "holds (one seed)" in text  # one seed: verdicts by sign, and say so
    assert "[1 none]" in text  # a run that never settled is counted, not averaged
    assert results["timing_estimate"]["estimate_min"] is not None and "an estimate, not a measurement" in text
    assert rd.foreign_numbers(text, [json.loads(json.dumps(results, default=float))]) == []


PLAN = {"runs": 81, "sim_s": 4470.0}


def _runs(keys, presets=(("paper", ("no_mff", "mff")), ("suite", ("no_mff", "mff", "mff_ff"))), seeds=(1, 2, 3)):
    """A clean set of synthetic runs (the shape reproduce.py writes) of the given experiment keys."""
    return [
        _run(p, key, v if key != "e2_still" else "still", seed, "a" * 40, duration=20.0 if key == "e1" else 60.0)
        | {"exit_code": 0, "attempts": 1, "failed_attempts": []}
        for p, variants in presets
        for key in keys
        for v in (variants if key != "e2_still" else ("still",))
        for seed in seeds
    ]


def _complete(runs, **extra):
    return rd.complete(
        {"runs": runs, "command": "vs-run --reproduce", "jobs": 1, "plan_full": PLAN, "expected_commit": "a" * 40}
        | extra
    )


@pytest.mark.parametrize(
    "keys, absent",
    [((*rd.E2_KEYS, "e2_still"), ("e1", "e3")), (("e3",), ("e1", "e2_T60"))],
    ids=["e2-only", "e3-only"],
)
def test_a_subset_renders_with_na_for_what_it_did_not_run(keys, absent):
    """`vs-run --reproduce --only e2` (or e3): the template's placeholders of the experiments not run read n/a,
    their claims are 'not measured' because not run, and the document states no number results.json lacks."""
    results = _complete(_runs(keys))
    text = rd.render(results, template=rd.TEMPLATE.read_text())
    assert "### Preset paper" in text and "### Preset suite" in text
    assert f"Invalid estimates (% of the frames): {rd.NA} with MFF, {rd.NA}" in text  # no E1 runs
    for p in ("paper", "suite"):
        for claim_id, c in results["claims"][p].items():
            if claim_id.startswith(absent):
                assert c["verdict"] == "not measured" and c["cause"] == rd.NOT_RUN, (p, claim_id)
    if "e3" in keys:
        assert "no E2 run of this preset" in text
    else:
        assert "Our RMS errors against the paper's Table 3" in text
    assert rd.foreign_numbers(text, [json.loads(json.dumps(results, default=float))]) == []


def test_a_typo_in_a_placeholder_still_raises():
    """n/a is only for a preset, experiment or variant the results lack; any other missing name is an error,
    in a subset and in a complete reproduction alike."""
    full = _complete(_runs(("e1", *rd.E2_KEYS, "e2_still", "e3")))
    e2 = _complete(_runs(rd.E2_KEYS))
    presets = ["paper", "suite"]
    block = "<!-- per-preset -->\n{}\n<!-- /per-preset -->\n"
    # inside a per-preset block summary.… and claims.… are read under the preset
    ok = block.format("{{summary.e1.mff.invalid_pct}} {{summary.e3.mff_ff.x}}")
    assert rd.NA not in rd.render_template(ok, full, ["suite"])
    assert rd.render_template(ok, e2, presets).split() == [rd.NA] * 4
    for typo in (
        "{{summary.e1.mff.invalid_pc}}",  # a column
        "{{summary.e1.mf.invalid_pct}}",  # a variant
        "{{summary.e4.mff.invalid_pct}}",  # an experiment
        "{{claims.e1_settles_fastr.verdict}}",  # a claim
        "{{summary.mff.e1.x}}",  # a known name at the wrong place
        "{{preset_txt.P}}",  # a section
    ):
        for results in (full, e2):
            with pytest.raises(KeyError, match="is not in the results"):
                rd.render_template(block.format(typo), results, presets)
    with pytest.raises(KeyError):
        rd.render_template("{{sumary.paper.e1.mff.x}}", full, presets)
    with pytest.raises(KeyError):
        rd.render_template("{{summary.sute.e1.mff.x}}", full, presets)  # an unknown preset is a typo


def test_the_header_states_the_start_commit_exit_codes_and_retries():
    runs = _runs(("e1",), presets=(("suite", ("no_mff", "mff")),))
    clean = _complete(runs)
    head = "\n".join(rd.header(clean))
    assert f"started at commit `{'a' * 40}`; every run's recorded commit equals it" in head
    assert "Every run exited with code 0. No run needed a retry." in head
    assert "with a clean tree" in head and "Warning" not in head

    runs[1] |= {
        "attempts": 2,
        "failed_attempts": [{"exit_code": 1, "reason": "no progress for 60 s", "wall_s": 75.5}],
    }
    runs[2] |= {"exit_code": 1}
    bad = _complete(runs)
    text = rd.render(bad, template="")
    head = "\n".join(rd.header(bad))
    assert "**Warning: 1 of 6 runs failed (non-zero exit code):** suite/e1-no_mff-seed3 (exit 1)" in head
    assert "clean tree" not in head and "without uncommitted changes" in head  # never "clean" when a run failed
    assert "every run's recorded commit equals it" in head
    assert "**1 run(s) needed a retry**" in head
    assert "suite/e1-no_mff-seed2 (2 attempts; first attempt: exit 1, no progress for 60 s)" in head
    row = next(line for line in text.splitlines() if line.startswith("| suite/e1-no_mff-seed2 |"))
    assert "| 0 | **2** (first attempt: exit 1, no progress for 60 s) |" in row
    row = next(line for line in text.splitlines() if line.startswith("| suite/e1-no_mff-seed3 |"))
    assert "| 1 ⚠ | 1 |" in row
    assert rd.foreign_numbers(text, [json.loads(json.dumps(bad, default=float))]) == []

    runs[3]["run"]["git_commit"] = "b" * 40  # a run at another commit than the start's
    head = "\n".join(rd.header(_complete(runs)))
    assert "1 run(s) recorded another commit**: suite/e1-mff-seed1." in head
    assert "Not a reproduction at one clean commit" in head and "clean tree" not in head


def test_the_header_names_the_results_file_the_document_was_built_from(tmp_path):
    """paper_start/RESULTS.md is built from its own results.json: its header must not name the reproduction's."""
    results = _complete(_runs(("e1",), presets=(("suite", ("no_mff", "mff")),)))
    assert "from docs/results/results.json " in "\n".join(rd.header(results))  # the default: the reproduction
    other = rd.REPO / "docs" / "results" / "paper_start" / "results.json"
    head = "\n".join(rd.header(results, other))
    assert "from docs/results/paper_start/results.json " in head and "docs/results/results.json" not in head
    src, doc = tmp_path / "results.json", tmp_path / "RESULTS.md"
    src.write_text(json.dumps(results, default=float))
    rd.build(src, doc, readme=None)
    assert f"generated by vs_analysis/results_doc.py from {src.resolve()} " in doc.read_text()


def test_older_results_without_exit_codes_attempts_or_start_commit():
    """results.json written before the retry (no attempts, failed_attempts) and before expected_commit."""
    runs = _runs(("e1",), presets=(("suite", ("no_mff", "mff")),))
    for r in runs:
        for k in ("attempts", "failed_attempts", "exit_code"):
            r.pop(k)
    results = rd.complete({"runs": runs, "command": "vs-run --reproduce", "jobs": 1})
    head = "\n".join(rd.header(results))
    assert "The commit the reproduction started at is not recorded in these results." in head
    assert "Exit codes: not recorded in these results. No run needed a retry." in head
    assert all(rd.normalise_run(r)["attempts"] == 1 for r in runs)


def test_absolute_errors_against_the_paper_are_computed_per_preset():
    """The discussion's comparison with Table 3 is generated: a preset with larger errors is not called smaller."""
    t3 = rd.paper_numbers()["table3"]
    cols = [c for c, _ in rd.ERROR_COLUMNS]

    def preset(scale):
        return {k: {v: {c: _st(t3[k][v][c] * scale, 0.0) for c in cols} for v in ("no_mff", "mff")} for k in rd.E2_KEYS}

    mixed = preset(0.5)
    mixed["e2_T20"]["mff"]["y"] = _st(t3["e2_T20"]["mff"]["y"] * 2, 0.0)
    got = rd.errors_vs_paper({"summary": {"paper": preset(4.0), "suite": mixed, "x": {}}, "paper": {"table3": t3}})
    assert "are larger in every condition for x, y, z, ε1, ε2, ε3" in got["paper"]
    assert "smaller" not in got["paper"]
    assert "smaller in every condition for x, z, ε1, ε2, ε3" in got["suite"]
    assert "smaller in some conditions and larger or equal in others for y" in got["suite"]
    assert "no E2 run" in got["x"]
    template = rd.TEMPLATE.read_text()
    assert "{{errors_vs_paper.P}}" in template and "errors are smaller than the paper's" not in template


def test_a_resumed_set_states_what_was_kept_and_claims_no_whole_wall_time():
    runs = _runs(("e1",), presets=(("suite", ("no_mff", "mff")),))
    whole = "\n".join(rd.runs_table(_complete(runs, wall_s_total=1234.5)))
    assert "the whole set took 1234.5 s" in whole and "resumed" not in whole
    loaded = _complete(
        runs, wall_s_total=1234.5, provenance={"cores": 2, "load": {"during_mean": 6.8, "during_max": 9.4}}
    )
    assert "load average during it 6.8 mean, 9.4 max, on 2 cores" in "\n".join(rd.runs_table(loaded))
    resumed = _complete(
        runs, wall_s_total=None, resumed={"kept": [r["name"] for r in runs[:4]], "wall_s_this_invocation": 99.5}
    )
    text = "\n".join(rd.runs_table(resumed))
    assert "the whole set took" not in text
    assert "4 of 6 runs were kept from an earlier invocation at the same commit" in text and "took 99.5 s" in text
    assert rd.foreign_numbers(text, [json.loads(json.dumps(resumed, default=float))]) == []


def test_a_document_rebuilt_at_another_commit_says_so():
    runs = _runs(("e1",), presets=(("suite", ("no_mff", "mff")),))
    same = "\n".join(rd.header(_complete(runs, document={"commit": "a" * 40, "date": "2026-12-20 05:00 UTC"})))
    assert "rebuilt" not in same
    later = _complete(runs, document={"commit": "b" * 40, "date": "2026-12-20 05:00 UTC"})
    head = "\n".join(rd.header(later))
    assert f"rebuilt (`vs-run --reproduce --report-only`) at commit `{'b' * 40}` on 2026-12-20 05:00 UTC" in head
    assert f"started at commit `{'a' * 40}`" in head  # the runs' commit is still the one named for the figures
    moved = _complete(runs, document={"commit": "b" * 40, "date": "2026-12-20 05:00 UTC", "how": "reproduce"})
    assert f"written at commit `{'b' * 40}` (HEAD moved during the runs)" in "\n".join(rd.header(moved))


def test_the_paper_ga_cause_quotes_its_benchmark_s_counts(tmp_path):
    near = [0.05, 0.05, 0.08, 0.1, 0.1, 0.1]
    configs = {c: {"ga_preset": "paper"} for c in rd.FRESH_GA_QUOTED}
    configs["paper_start_near"]["start_around_truth"] = near
    configs["paper_start_near2"]["start_around_truth"] = [2 * h for h in near]
    configs["paper_start_near4"]["start_around_truth"] = [4 * h for h in near]
    summary = {c: {"valid_within_horizon": k, "runs": 32} for k, c in enumerate(rd.FRESH_GA_QUOTED)}
    doc = {"provenance": {"git_commit": "a" * 40}, "figures": {"generations": 300, "configs": configs}}
    path = tmp_path / "fresh.json"
    path.write_text(json.dumps(doc | {"figures": doc["figures"] | {"summary": summary}}))
    text = rd.fresh_ga_counts(path)
    assert "within 300 generations: from a random population over the whole box: 0 of 32; first population " in text
    assert (
        "round the true pose: 1 of 32; round it, 2 times as wide: 2 of 32; round it, 4 times as wide: 3 of 32" in text
    )
    assert "± 50 mm in x and y, ± 80 mm in z, ± 0.1 in each quaternion component" in text
    del summary["paper_one_gene"]
    path.write_text(json.dumps(doc | {"figures": doc["figures"] | {"summary": summary}}))
    with pytest.raises(KeyError, match="no runs of paper_one_gene"):
        rd.fresh_ga_counts(path)


def test_a_preset_s_claims_of_experiments_it_cannot_run_are_not_applicable_and_not_counted():
    runs = _runs(("e1", *rd.E2_KEYS, "e2_still"), presets=(("paper_start", ("no_mff", "mff")),))
    results = _complete(runs, preset_experiments={"paper_start": ["e1", "e2"]})
    cl = results["claims"]["paper_start"]
    assert {k for k, c in cl.items() if c["verdict"] == rd.NOT_APPLICABLE} == {k for k in cl if k.startswith("e3")}
    assert cl["e3_lags_less"]["figure"] == "the preset paper_start runs only E1, E2"
    assert results["claims_count"]["paper_start"]["of"] == len(cl) - 2
    without = _complete(runs)["claims"]["paper_start"]  # no restriction recorded: E3 is a subset's "not run"
    assert without["e3_lags_less"]["verdict"] == "not measured" and without["e3_lags_less"]["cause"] == rd.NOT_RUN


def test_the_fresh_ga_benchmark_still_shows_what_the_paper_ga_cause_says():
    """PAPER_GA_CAUSE's words against bench_fresh_ga_start.json: the paper GA rarely acquires from the whole box,
    mostly with its first population round the true pose, less the wider that is; a weaker selection or a one-gene
    mutation does not free it."""
    s = json.loads((rd.REPO / rd.PAPER_GA_CAUSE[1]).read_text())["figures"]["summary"]
    valid = {c: s[c]["valid_within_horizon"] / s[c]["runs"] for c in rd.FRESH_GA_QUOTED}
    assert valid["paper"] < 0.25 < 0.5 < valid["paper_start_near"]  # "rarely" / "in most starts"
    assert valid["paper_start_near"] > valid["paper_start_near2"] > valid["paper_start_near4"]  # "the wider ..."
    assert max(valid["paper_low_pressure"], valid["paper_one_gene"]) < 0.25  # "neither ... frees them"


def test_only_a_paper_preset_s_unisolated_cause_quotes_the_invalid_share():
    cells = _cells(1.1, invalid_pct=40.0)
    assert all("invalid estimates" not in c.get("cause", "") for c in rd.claims_for(cells, "suite").values())
    start = rd.claims_for(cells, "paper_start")
    failing = [c for c in start.values() if c.get("cause", "").startswith(rd.NOT_ISOLATED)]
    assert failing and all("invalid estimates in 40.0 % of the frames" in c["cause"] for c in failing)
