"""docs/RESULTS.md is built from docs/results/results.json and states no number that file does not contain; the
discussion template has no literal numbers; README's results table is RESULTS.md's; the header and the tables say
what the runs were (commits, dirty runs, failures, retries, a subset, a rebuild); DEVIATIONS.md is generated from
benchmarks/results/deviations.json. (Issue #18, item 3: this is the consistency test of make test.) The claims'
verdicts and causes: tests/unit/test_results_claims.py; the statistics: tests/unit/test_results_statistics.py."""

from __future__ import annotations

import json

import pytest

from vs_analysis import paths, results_doc
from vs_analysis import runs as rn
from vs_analysis import tables as tb
from vs_analysis import template as tp
from vs_analysis.claims import NOT_APPLICABLE, NOT_RUN
from vs_interfaces import paper


@pytest.fixture(scope="module")
def results() -> dict:
    return json.loads(paths.RESULTS_JSON.read_text())


def test_results_json_derived_sections_are_up_to_date(results):
    """The summary, claims, commits and paper numbers in results.json are what the code computes from its runs."""
    again = results_doc.complete(results)
    for key in ("paper", "summary", "claims", "paper_claims", "commits", "thresholds", "timing_by_experiment"):
        assert results[key] == json.loads(json.dumps(again[key], default=float)), key


def test_results_md_is_what_results_json_builds(results):
    assert paths.RESULTS_MD.read_text() == results_doc.render(results), (
        "docs/RESULTS.md differs from what docs/results/results.json builds: run "
        "`.venv/bin/vs-run --reproduce --report-only` (and do not edit RESULTS.md by hand)"
    )


def test_results_md_states_no_number_results_json_lacks(results):
    foreign = tp.foreign_numbers(paths.RESULTS_MD.read_text(), [results])
    assert foreign == [], f"numbers in docs/RESULTS.md that results.json does not contain: {foreign}"


def test_the_number_check_catches_a_hand_typed_number(results):
    text = paths.RESULTS_MD.read_text() + "\nWith MFF the hand settles after 3.14159 s, 2718 frames.\n"
    assert tp.foreign_numbers(text, [results]) == ["3.14159", "2718"]
    # references, component names, code and links are not results
    assert tp.numbers_in("Eq. 19, Table 3, ε1, e2_T60, `abc123`, [x](results/e1-seed2.png), #13") == []


def test_template_states_no_literal_number():
    assert tp.template_literals(paths.TEMPLATE.read_text()) == []
    assert tp.template_literals("settles in {{summary.x:.2f}} s, not 4.3 s") == ["4.3"]


def test_readme_results_table_is_results_md_s():
    block = tp.extract_block(paths.RESULTS_MD.read_text(), tb.BLOCK)
    assert tp.extract_block(paths.README.read_text(), tb.BLOCK) == block, (
        "README's results table differs from docs/RESULTS.md: run `.venv/bin/vs-run --reproduce --report-only`"
    )


def test_header_states_the_commits_and_dirty_runs(results):
    text = paths.RESULTS_MD.read_text()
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
                            f"| {p} | {rn.VARIANT_TEXT[v]} |" in line and "†" in line for line in text.splitlines()
                        ) or any(
                            f"| {rn.VARIANT_TEXT[v]} | {p} |" in line and "†" in line for line in text.splitlines()
                        )


def test_paper_numbers_are_vs_interfaces_paper(results):
    for (T, mff), vals in paper.TABLE3.items():
        row = results["paper"]["table3"][f"e2_T{T}"]["mff" if mff else "no_mff"]
        assert [row[c] for c in ("fbar", "x", "y", "z", "eps1", "eps2", "eps3")] == list(vals)


def test_odd_runs_are_named():
    runs = [
        rn.normalise_run({"key": "e1", "seed": 1, "preset": "paper", "variant": "mff", "run": {"git_commit": "abc"}}),
        rn.normalise_run(
            {"key": "e1", "seed": 2, "preset": "paper", "variant": "mff", "run": {"git_commit": "abc-dirty"}}
        ),
    ]
    assert rn.odd_runs(runs, "abc") == ["paper/e1-mff-seed2"]
    assert rn.commits(runs)["one_clean_commit"] is False


def test_deviations_md_is_generated_from_its_json(tmp_path):
    out = results_doc.write_deviations(out=tmp_path / "DEVIATIONS.md")
    assert paths.DEVIATIONS_MD.read_text() == out.read_text(), (
        "run `.venv/bin/python scripts/deviations.py --docs-only`"
    )
    doc = json.loads(paths.DEVIATIONS_JSON.read_text())
    assert tp.foreign_numbers(out.read_text(), [doc]) == []
    assert tp.template_literals(paths.DEVIATIONS_TEMPLATE.read_text()) == []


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
        for key in ("e1", *rn.E2_KEYS, "e3")
        for v in variants
    ]
    plan = {"runs": 81, "sim_s": 4470.0}
    results = results_doc.complete(
        {
            "runs": runs,
            "command": "vs-run --reproduce --quick --allow-dirty",
            "quick": True,
            "jobs": 2,
            "plan_full": plan,
        }
    )
    text = results_doc.render(results, template=paths.TEMPLATE.read_text())
    assert "Quick run (`--quick`): one seed per condition" in text
    assert "Not a reproduction at one clean commit" in text and "15 of them made with uncommitted changes" in text
    rows = [line for line in text.splitlines() if line.startswith("| suite")]
    assert rows and all("†" in line for line in rows)
    assert not any("†" in line for line in text.splitlines() if line.startswith("| paper |"))
    assert "### Preset paper" in text and "### Preset suite" in text  # the discussion, per preset
    assert "holds (one seed)" in text  # one seed: verdicts by sign, and say so
    assert "[1 none]" in text  # a run that never settled is counted, not averaged
    assert results["timing_estimate"]["estimate_min"] is not None and "an estimate, not a measurement" in text
    assert tp.foreign_numbers(text, [json.loads(json.dumps(results, default=float))]) == []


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
    return results_doc.complete(
        {"runs": runs, "command": "vs-run --reproduce", "jobs": 1, "plan_full": PLAN, "expected_commit": "a" * 40}
        | extra
    )


@pytest.mark.parametrize(
    "keys, absent",
    [((*rn.E2_KEYS, "e2_still"), ("e1", "e3")), (("e3",), ("e1", "e2_T60"))],
    ids=["e2-only", "e3-only"],
)
def test_a_subset_renders_with_na_for_what_it_did_not_run(keys, absent):
    """`vs-run --reproduce --only e2` (or e3): the template's placeholders of the experiments not run read n/a,
    their claims are 'not measured' because not run, and the document states no number results.json lacks."""
    results = _complete(_runs(keys))
    text = results_doc.render(results, template=paths.TEMPLATE.read_text())
    assert "### Preset paper" in text and "### Preset suite" in text
    assert f"Invalid estimates (% of the frames): {tp.NA} with MFF, {tp.NA}" in text  # no E1 runs
    for p in ("paper", "suite"):
        for claim_id, c in results["claims"][p].items():
            if claim_id.startswith(absent):
                assert c["verdict"] == "not measured" and c["cause"] == NOT_RUN, (p, claim_id)
    if "e3" in keys:
        assert "no E2 run of this preset" in text
    else:
        assert "Our RMS errors against the paper's Table 3" in text
    assert tp.foreign_numbers(text, [json.loads(json.dumps(results, default=float))]) == []


def test_a_typo_in_a_placeholder_still_raises():
    """n/a is only for a preset, experiment or variant the results lack; any other missing name is an error,
    in a subset and in a complete reproduction alike."""
    full = _complete(_runs(("e1", *rn.E2_KEYS, "e2_still", "e3")))
    e2 = _complete(_runs(rn.E2_KEYS))
    presets = ["paper", "suite"]
    block = "<!-- per-preset -->\n{}\n<!-- /per-preset -->\n"
    # inside a per-preset block summary.… and claims.… are read under the preset
    ok = block.format("{{summary.e1.mff.invalid_pct}} {{summary.e3.mff_ff.x}}")
    assert tp.NA not in tp.render_template(ok, full, ["suite"], results_doc.SHAPE)
    assert tp.render_template(ok, e2, presets, results_doc.SHAPE).split() == [tp.NA] * 4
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
                tp.render_template(block.format(typo), results, presets, results_doc.SHAPE)
    with pytest.raises(KeyError):
        tp.render_template("{{sumary.paper.e1.mff.x}}", full, presets, results_doc.SHAPE)
    with pytest.raises(KeyError):
        tp.render_template("{{summary.sute.e1.mff.x}}", full, presets, results_doc.SHAPE)  # an unknown preset is a typo


def test_the_header_states_the_start_commit_exit_codes_and_retries():
    runs = _runs(("e1",), presets=(("suite", ("no_mff", "mff")),))
    clean = _complete(runs)
    head = "\n".join(tb.header(clean))
    assert f"started at commit `{'a' * 40}`; every run's recorded commit equals it" in head
    assert "Every run exited with code 0. No run needed a retry." in head
    assert "with a clean tree" in head and "Warning" not in head

    runs[1] |= {
        "attempts": 2,
        "failed_attempts": [{"exit_code": 1, "reason": "no progress for 60 s", "wall_s": 75.5}],
    }
    runs[2] |= {"exit_code": 1}
    bad = _complete(runs)
    text = results_doc.render(bad, template="")
    head = "\n".join(tb.header(bad))
    assert "**Warning: 1 of 6 runs failed (non-zero exit code):** suite/e1-no_mff-seed3 (exit 1)" in head
    assert "clean tree" not in head and "without uncommitted changes" in head  # never "clean" when a run failed
    assert "every run's recorded commit equals it" in head
    assert "**1 run(s) needed a retry**" in head
    assert "suite/e1-no_mff-seed2 (2 attempts; first attempt: exit 1, no progress for 60 s)" in head
    row = next(line for line in text.splitlines() if line.startswith("| suite/e1-no_mff-seed2 |"))
    assert "| 0 | **2** (first attempt: exit 1, no progress for 60 s) |" in row
    row = next(line for line in text.splitlines() if line.startswith("| suite/e1-no_mff-seed3 |"))
    assert "| 1 ⚠ | 1 |" in row
    assert tp.foreign_numbers(text, [json.loads(json.dumps(bad, default=float))]) == []

    runs[3]["run"]["git_commit"] = "b" * 40  # a run at another commit than the start's
    head = "\n".join(tb.header(_complete(runs)))
    assert "1 run(s) recorded another commit**: suite/e1-mff-seed1." in head
    assert "Not a reproduction at one clean commit" in head and "clean tree" not in head


def test_the_header_names_the_results_file_the_document_was_built_from(tmp_path):
    """paper_start/RESULTS.md is built from its own results.json: its header must not name the reproduction's."""
    results = _complete(_runs(("e1",), presets=(("suite", ("no_mff", "mff")),)))
    assert "from docs/results/results.json " in "\n".join(tb.header(results))  # the default: the reproduction
    other = paths.REPO / "docs" / "results" / "paper_start" / "results.json"
    head = "\n".join(tb.header(results, other))
    assert "from docs/results/paper_start/results.json " in head and "docs/results/results.json" not in head
    src, doc = tmp_path / "results.json", tmp_path / "RESULTS.md"
    src.write_text(json.dumps(results, default=float))
    results_doc.build(src, doc, readme=None)
    assert f"generated by vs_analysis/results_doc.py from {src.resolve()} " in doc.read_text()


def test_older_results_without_exit_codes_attempts_or_start_commit():
    """results.json written before the retry (no attempts, failed_attempts) and before expected_commit."""
    runs = _runs(("e1",), presets=(("suite", ("no_mff", "mff")),))
    for r in runs:
        for k in ("attempts", "failed_attempts", "exit_code"):
            r.pop(k)
    results = results_doc.complete({"runs": runs, "command": "vs-run --reproduce", "jobs": 1})
    head = "\n".join(tb.header(results))
    assert "The commit the reproduction started at is not recorded in these results." in head
    assert "Exit codes: not recorded in these results. No run needed a retry." in head
    assert all(rn.normalise_run(r)["attempts"] == 1 for r in runs)


def test_a_resumed_set_states_what_was_kept_and_claims_no_whole_wall_time():
    runs = _runs(("e1",), presets=(("suite", ("no_mff", "mff")),))
    whole = "\n".join(tb.runs_table(_complete(runs, wall_s_total=1234.5)))
    assert "the whole set took 1234.5 s" in whole and "resumed" not in whole
    loaded = _complete(
        runs, wall_s_total=1234.5, provenance={"cores": 2, "load": {"during_mean": 6.8, "during_max": 9.4}}
    )
    assert "load average during it 6.8 mean, 9.4 max, on 2 cores" in "\n".join(tb.runs_table(loaded))
    resumed = _complete(
        runs, wall_s_total=None, resumed={"kept": [r["name"] for r in runs[:4]], "wall_s_this_invocation": 99.5}
    )
    text = "\n".join(tb.runs_table(resumed))
    assert "the whole set took" not in text
    assert "4 of 6 runs were kept from an earlier invocation at the same commit" in text and "took 99.5 s" in text
    assert tp.foreign_numbers(text, [json.loads(json.dumps(resumed, default=float))]) == []


def test_a_document_rebuilt_at_another_commit_says_so():
    runs = _runs(("e1",), presets=(("suite", ("no_mff", "mff")),))
    same = "\n".join(tb.header(_complete(runs, document={"commit": "a" * 40, "date": "2026-12-20 05:00 UTC"})))
    assert "rebuilt" not in same
    later = _complete(runs, document={"commit": "b" * 40, "date": "2026-12-20 05:00 UTC"})
    head = "\n".join(tb.header(later))
    assert f"rebuilt (`vs-run --reproduce --report-only`) at commit `{'b' * 40}` on 2026-12-20 05:00 UTC" in head
    assert f"started at commit `{'a' * 40}`" in head  # the runs' commit is still the one named for the figures
    moved = _complete(runs, document={"commit": "b" * 40, "date": "2026-12-20 05:00 UTC", "how": "reproduce"})
    assert f"written at commit `{'b' * 40}` (HEAD moved during the runs)" in "\n".join(tb.header(moved))


def test_a_preset_s_claims_of_experiments_it_cannot_run_are_not_applicable_and_not_counted():
    runs = _runs(("e1", *rn.E2_KEYS, "e2_still"), presets=(("paper_start", ("no_mff", "mff")),))
    results = _complete(runs, preset_experiments={"paper_start": ["e1", "e2"]})
    cl = results["claims"]["paper_start"]
    assert {k for k, c in cl.items() if c["verdict"] == NOT_APPLICABLE} == {k for k in cl if k.startswith("e3")}
    assert cl["e3_lags_less"]["figure"] == "the preset paper_start runs only E1, E2"
    assert results["claims_count"]["paper_start"]["of"] == len(cl) - 2
    without = _complete(runs)["claims"]["paper_start"]  # no restriction recorded: E3 is a subset's "not run"
    assert without["e3_lags_less"]["verdict"] == "not measured" and without["e3_lags_less"]["cause"] == NOT_RUN
