"""vs-run reproduce without running the graph: the conditions of issue #18 (two presets, E1, E2 at three
periods, E3, with and without MFF, the suite's best feed-forward mode, a still-camera reference), each one a
valid vs-run scenario; a dirty tree is refused in one line before anything starts; the commit check names the
odd runs; --quick is one seed and says so; ``vs-run reproduce`` (alias ``vs-run --reproduce``) is a subcommand with
its own --help."""

from __future__ import annotations

import json
import subprocess

import numpy as np
import pytest

from vs_bringup import reproduce as rp
from vs_bringup import scenario as sc
from vs_bringup.run import main as vs_run_main


def test_conditions_cover_both_presets_every_experiment_and_variant():
    conds = rp.conditions(["paper", "suite"])
    keys = {(c.preset, c.key, c.variant) for c in conds}
    for p, variants in (("paper", ("no_mff", "mff")), ("suite", ("no_mff", "mff", "mff_ff"))):
        for key in ("e1", "e2_T60", "e2_T40", "e2_T20", "e3"):
            extra = set(rp.E3_EXTRA_VARIANTS.get(p, ())) if key == "e3" else set()
            assert {v for pp, k, v in keys if pp == p and k == key} == set(variants) | extra, (p, key)
        assert (p, "e2_still", "still") in keys
    # E3's 2 x 2 plus one: the suite's MFF with the target's motion and no servo feed-forward
    assert {v for pp, k, v in keys if k == "e3" and pp == "suite"} == {"no_mff", "mff", "mff_ff", "mff_target"}
    assert len(conds) == 2 * 5 + 3 * 5 + 2 + 1
    assert not any(c.variant == "mff_ff" for c in conds if c.preset == "paper")  # the paper has no feed-forward
    assert rp.conditions(list(rp.DEFAULT_PRESETS)) == conds  # paper_random_start is not part of the reproduction
    # paper_random_start: every experiment, as paper
    rand = rp.conditions(["paper_random_start"])
    assert {c.key for c in rand} == {"e1", "e2_T60", "e2_T40", "e2_T20", "e2_still", "e3"} and len(rand) == 2 * 5 + 1


def _load(argv: list[str]) -> dict:
    """The scenario a condition's vs-run command line loads (vs-run's own parsing of --mff/--preset/--set)."""
    sets = [argv[i + 1] for i, a in enumerate(argv) if a == "--set"]
    opt = {a: argv[i + 1] for i, a in enumerate(argv) if a in ("--mff", "--preset", "--feedforward")}
    s = sc.load(argv[1], sets=sets, mff=opt["--mff"], preset=opt["--preset"])
    if "--feedforward" in opt:
        for spec in s["nodes"].values():
            if spec["executable"] == "vs-servo":
                spec["params"]["feedforward"] = opt["--feedforward"]
    return s


def _servo(s: dict) -> dict:
    return next(sc.node_params(s, n) for n, sp in s["nodes"].items() if sp["executable"] == "vs-servo")


def _exe(s: dict, exe: str) -> dict:
    return next(sc.node_params(s, n) for n, sp in s["nodes"].items() if sp["executable"] == exe)


def test_every_condition_is_a_valid_scenario_with_its_method(tmp_path):
    from vs_recognition import settings as rec_settings

    for c in rp.conditions(["paper", "suite", "paper_random_start"]):
        s = _load(c.argv(2, tmp_path / "x"))  # validates every node parameter against its SPECS
        assert s["seed"] == 2 and s["_preset"] == c.preset
        assert _exe(s, "vs-sim")["realistic"] is True  # both presets: the realistic cameras
        rec = _exe(s, "vs-recognition")
        assert rec["ga_preset"] == ("paper" if c.preset.startswith("paper") else "suite")
        ga = rec_settings.build(rec).ga  # the node's own checks across parameters
        if c.preset == "paper":  # the paper's method starts round the stated pose, E3's derived one included
            assert ga.initial_population == "start"
            np.testing.assert_allclose(ga.start_c_psi_m, s["start_c_psi_m"])  # the scenario's, stated once
        else:
            assert ga.initial_population == "box"
        mffs = {"no_mff": "off", "mff": "hand", "mff_ff": "hand_target", "mff_target": "hand_target", "still": "off"}
        assert s["mff"] == mffs[c.variant]
        assert _servo(s).get("feedforward", "none") == ("goal_target" if c.variant == "mff_ff" else "none")
        if c.key.startswith("e2_T"):
            assert _servo(s)["sinusoid_period"] == float(c.key.removeprefix("e2_T")) == s["goal"]["period"]
        if c.key == "e2_still":
            assert _servo(s)["sinusoid_amplitude"] == 0.0 and s["duration"] == rp.STILL_DURATION_S


def test_only_selects_experiments_or_keys():
    assert {c.key for c in rp.conditions(["paper"], {"e2"})} == {"e2_T60", "e2_T40", "e2_T20", "e2_still"}
    assert {c.key for c in rp.conditions(["paper"], {"e2_T20", "e1"})} == {"e2_T20", "e1"}


def _git(repo, *args):
    subprocess.run(["git", "-C", str(repo), *args], check=True, capture_output=True)


@pytest.fixture()
def dirty_repo(tmp_path):
    repo = tmp_path / "repo"
    repo.mkdir()
    _git(repo, "init", "-q")
    (repo / "a.txt").write_text("1\n")
    _git(repo, "add", "a.txt")
    _git(repo, "-c", "user.name=t", "-c", "user.email=t@t", "commit", "-q", "-m", "c")
    assert rp.dirty_refusal(repo) is None
    (repo / "a.txt").write_text("2\n")
    return repo


@pytest.mark.process
def test_a_dirty_tree_is_refused_in_one_line_before_anything_starts(dirty_repo, tmp_path, capsys):
    out = tmp_path / "runs"
    assert rp.main(["--quick", "--only", "e1", "--out", str(out)], repo=dirty_repo) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "uncommitted changes" in err[0] and "--allow-dirty" in err[0]
    assert not out.exists()  # nothing started
    # the same through vs-run
    assert vs_run_main(["--reproduce", "--quick", "--only", "e1", "--out", str(out), "--dry-run"]) == 0


def test_reproduce_is_a_vs_run_subcommand_with_its_own_help(capsys):
    for argv in (["reproduce", "--help"], ["--reproduce", "--help"]):  # --reproduce first: the same command
        with pytest.raises(SystemExit) as exit_:
            vs_run_main(argv)
        assert exit_.value.code == 0
        out = capsys.readouterr().out
        assert out.startswith("usage: vs-run reproduce") and "--report-only" in out and "--mff" not in out, argv
    with pytest.raises(SystemExit):
        vs_run_main(["--help"])
    top = capsys.readouterr().out
    assert "reproduce" in top and "run one scenario" in top and "--report-only" not in top
    assert vs_run_main(["reproduce", "--quick", "--only", "e1", "--presets", "paper", "--dry-run"]) == 0
    assert len(capsys.readouterr().out.strip().splitlines()) == 2  # E1 without and with MFF
    # a first word that is no command is run's scenario; --reproduce after it is no alias but an unknown option
    with pytest.raises(SystemExit) as exit_:
        vs_run_main(["e1_step", "--reproduce"])
    assert exit_.value.code == 2 and "unrecognized arguments: --reproduce" in capsys.readouterr().err


def test_commit_check_names_the_odd_runs():
    runs = [
        {"name": "paper/e1-mff-seed1", "run": {"git_commit": "a" * 40}},
        {"name": "paper/e1-mff-seed2", "run": {"git_commit": "b" * 40 + "-dirty"}},
        {"name": "paper/e1-mff-seed3", "run": {}},
    ]
    assert rp.check_commits(runs, "a" * 40) == [
        "paper/e1-mff-seed2 (bbbbbbbbbb-dirty)",
        "paper/e1-mff-seed3 (none)",
    ]


def test_quick_is_one_seed_and_the_command_says_so(capsys):
    assert rp.main(["--quick", "--only", "e1", "--presets", "paper", "--dry-run"]) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    assert len(lines) == 2 and all("seed=1" in line for line in lines)
    assert rp.main(["--only", "e1", "--presets", "paper", "--dry-run"]) == 0
    assert len(capsys.readouterr().out.strip().splitlines()) == 2 * len(rp.DEFAULT_SEEDS)


def _shell_job(tmp_path, name: str, script: str) -> rp.Job:
    """A job whose 'vs-run' is a shell script (run in the job's folder: $1) -- real processes, no graph."""
    c = rp.Condition("suite", "e1", "mff", "e1_step")
    out = tmp_path / name
    return rp.Job(c, 1, out, ["sh", "-c", script, "sh", str(out)])


ANALYSIS = 'mkdir -p "$1/analysis" && echo "{}" > "$1/analysis/run_figures.json"'


@pytest.mark.process
def test_a_failed_run_is_run_again_and_its_first_attempt_is_kept(tmp_path):
    marker = tmp_path / "failed_once"
    flaky = _shell_job(
        tmp_path,
        "flaky",
        f"if [ ! -e {marker} ]; then touch {marker}; echo \"[vs-run] node 'servo' died\"; exit 1; fi; {ANALYSIS}",
    )
    fine = _shell_job(tmp_path, "fine", ANALYSIS)
    said: list[str] = []
    done = rp.run_jobs([flaky, fine], 2, said.append, retries=1)
    assert {j.out.name for j in done} == {"flaky", "fine"}
    assert (flaky.code, flaky.attempts, fine.attempts) == (0, 2, 1)
    (first,) = flaky.failed_attempts
    assert first["exit_code"] == 1 and "node 'servo' died" in first["reason"]
    assert "node 'servo' died" in (tmp_path / "flaky.attempt1.log").read_text()
    assert any("attempt 1 failed" in s for s in said)
    fig = rp.run_figures(flaky)
    assert fig["attempts"] == 2 and fig["failure"] is None and fig["failed_attempts"] == [first]


@pytest.mark.process
def test_a_run_that_fails_every_attempt_or_writes_no_analysis_or_hangs_is_failed(tmp_path):
    broken = _shell_job(tmp_path, "broken", 'echo "[vs-run] sim died"; exit 1')
    silent = _shell_job(tmp_path, "silent", "exit 0")  # exit 0 without the analysis: a failure, not "commit none"
    hung = _shell_job(tmp_path, "hung", "exec sleep 60")  # exec: SIGINT reaches the sleeping process
    done = rp.run_jobs([broken, silent, hung], 3, lambda s: None, retries=1, timeout_s=1.0)
    by = {j.out.name: j for j in done}
    assert by["broken"].attempts == 2 and rp.failure_reason(by["broken"]).startswith("exit code 1: [vs-run] sim died")
    assert "no analysis/run_figures.json" in rp.run_figures(by["silent"])["failure"]
    assert by["hung"].code == 124 and "job timeout" in rp.failure_reason(by["hung"])
    assert by["hung"].wall_s < 30  # stopped by SIGINT, not left running
    no_retry = _shell_job(tmp_path, "once", "exit 3")
    (j,) = rp.run_jobs([no_retry], 1, lambda s: None, retries=0)
    assert j.attempts == 1 and j.code == 3


def test_e1_runs_longer_than_the_paper_s_settling_time():
    e1 = [c for c in rp.conditions(["paper", "suite"]) if c.key == "e1"]
    assert e1 and all(f"duration={rp.E1_DURATION_S}" in c.sets for c in e1)
    assert rp.E1_DURATION_S > 30.0  # the paper's E1 without MFF settles after about 30 s
    assert rp.full_plan()["sim_s_by_key"]["e1"] == rp.E1_DURATION_S * 5 * len(rp.DEFAULT_SEEDS)


@pytest.mark.process
def test_an_uncommitted_template_of_the_document_counts_as_dirty(tmp_path):
    repo = tmp_path / "repo"
    (repo / "docs").mkdir(parents=True)
    _git(repo, "init", "-q")
    (repo / "docs" / "RESULTS.template.md").write_text("{{x}}\n")
    (repo / "docs" / "notes.md").write_text("a\n")
    _git(repo, "add", ".")
    _git(repo, "-c", "user.name=t", "-c", "user.email=t@t", "commit", "-q", "-m", "c")
    assert rp.dirty_refusal(repo) is None
    (repo / "docs" / "notes.md").write_text("b\n")  # other markdown: written by scripts, ignored
    assert rp.dirty_refusal(repo) is None
    (repo / "docs" / "RESULTS.template.md").write_text("{{y}}\n")  # an input of RESULTS.md: refused
    why = rp.dirty_refusal(repo)
    assert why is not None and "RESULTS.template.md" in why and "--allow-dirty" in why


def _passing_job(tmp_path, name, commit, seed=1, mff="hand"):
    """A job whose 'vs-run' writes a recording and an analysis that records ``commit``, ``seed`` and ``mff``."""
    run = json.dumps({"run": {"git_commit": commit, "seed": str(seed), "mff": mff}}).replace('"', '\\"')
    script = f'echo mcap > "$1/run.mcap" && mkdir -p "$1/analysis" && echo "{run}" > "$1/analysis/run_figures.json"'
    job = _shell_job(tmp_path, name, script)
    return rp.Job(job.condition, seed, job.out, job.argv)


@pytest.mark.process
def test_resume_keeps_only_a_passed_unchanged_run_of_the_same_command_at_this_commit(tmp_path):
    """A finished run leaves job.json; --resume keeps it only when its command is the same, it passed, its files
    are unchanged, and its analysis records this clean commit, this seed and this MFF. A run stopped midway (no
    job.json) runs again, and so does everything on a dirty tree."""
    commit = "c" * 40
    marker = tmp_path / "failed_once"
    passed = _passing_job(tmp_path, "passed", commit)
    passed.argv[2] = f"if [ ! -e {marker} ]; then touch {marker}; exit 1; fi; " + passed.argv[2]
    failed = _shell_job(tmp_path, "failed", "exit 2")
    rp.run_jobs([passed, failed], 2, lambda s: None, retries=1)
    record = json.loads((passed.out / rp.JOB_RECORD).read_text())
    assert (record["argv"], record["exit_code"], record["failure"], len(record["failed_attempts"])) == (
        passed.argv, 0, None, 1
    )  # fmt: skip
    assert set(record["sha256"]) == set(rp.RECORDED_FILES) and not (passed.out / "job.json.tmp").exists()

    def again():
        return rp.Job(passed.condition, 1, passed.out, list(passed.argv))

    j = again()
    assert rp.resumable(j, commit) is None
    assert (j.code, j.wall_s, j.attempts) == (0, passed.wall_s, 2)  # what run_figures reports
    assert rp.run_figures(j)["failed_attempts"] == passed.failed_attempts
    kept, to_run, why = rp.plan_resume([again(), failed], commit)
    assert [k.out for k in kept] == [passed.out] and to_run == [failed] and list(why) == ["suite/e1-mff-seed1"]

    assert rp.resumable(again(), "d" * 40) == f"it ran at {'c' * 10}, not {'d' * 10}"
    assert rp.resumable(again(), commit + "-dirty").startswith("the tree is not one clean commit")
    other = again()
    other.argv = [*other.argv, "--extra"]
    assert rp.resumable(other, commit) == "its command differs"
    assert rp.resumable(failed, commit) == "it failed (exit code 2: )"
    assert rp.resumable(_shell_job(tmp_path, "never_ran", "x"), commit).startswith("no job.json")
    wrong_seed = rp.Job(passed.condition, 2, passed.out, list(passed.argv))
    assert rp.resumable(wrong_seed, commit) == "its recording has seed 1, MFF hand"
    (passed.out / "run.mcap").write_text("another recording")  # e.g. a hand-run vs-run --out into the folder
    assert rp.resumable(again(), commit) == "run.mcap changed since the run finished"
    (passed.out / rp.JOB_RECORD).write_text('{"argv": [')  # cut short when the run was killed
    assert rp.resumable(again(), commit) == "job.json is unreadable"


def test_resume_is_in_the_command():
    a = rp.main.__globals__["argparse"].Namespace(
        presets=list(rp.DEFAULT_PRESETS), only=None, quick=False, seeds=list(rp.DEFAULT_SEEDS), jobs=2,
        allow_dirty=False, resume=True, set=[],
    )  # fmt: skip
    assert rp._command(a) == "vs-run reproduce --jobs 2 --resume"


def test_the_command_names_out_and_results_when_they_are_not_the_defaults():
    """The recorded command rebuilds the same files: a subset's go to its own folder."""
    ns = rp.main.__globals__["argparse"].Namespace
    common = dict(only=None, quick=False, seeds=list(rp.DEFAULT_SEEDS), jobs=2, allow_dirty=False, resume=False, set=[])
    whole = ns(presets=list(rp.DEFAULT_PRESETS), out=rp.DEFAULT_OUT, results=rp.RESULTS_JSON, **common)
    assert rp._command(whole) == "vs-run reproduce --jobs 2"
    out = rp.REPO / "runs" / "paper_random_start"
    subset = ns(presets=["paper_random_start"], out=out, results=out / "results.json", **common)
    assert rp._command(subset) == "vs-run reproduce --presets paper_random_start --jobs 2 --out runs/paper_random_start"
    documented = ns(
        presets=["paper_random_start"],
        out=out,
        results=rp.DOCS / "results" / "paper_random_start" / "results.json",
        **common,
    )
    assert rp._command(documented) == (
        "vs-run reproduce --presets paper_random_start --jobs 2 --out runs/paper_random_start "
        "--results docs/results/paper_random_start/results.json"
    )


def test_only_the_documented_results_write_docs_results_md_and_the_readme(tmp_path, monkeypatch, capsys):
    """--report-only (or a run) on other results writes their RESULTS.md beside them and leaves README alone."""
    calls = []
    monkeypatch.setattr(rp, "dirty_refusal", lambda repo=rp.REPO: None)
    monkeypatch.setattr(rp, "report", lambda results, doc, readme, repo: calls.append((results, doc, readme)))
    other = tmp_path / "paper_random_start" / "results.json"
    assert rp.main(["--report-only", "--results", str(other)]) == 0
    assert calls[-1] == (other, other.resolve().parent / "RESULTS.md", False)
    assert rp.main(["--report-only"]) == 0
    assert calls[-1] == (rp.RESULTS_JSON, None, True)  # None: report's default, docs/RESULTS.md
