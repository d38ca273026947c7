"""vs-run --reproduce without running the graph: the conditions of issue #18 (two presets, E1, E2 at three
periods, E3, with and without MFF, the suite's best feed-forward mode, a still-camera reference), each one a
valid vs-run scenario; a dirty tree is refused in one line before anything starts; the commit check names the
odd runs; --quick is one seed and says so."""

from __future__ import annotations

import subprocess

import pytest

from vs_bringup import reproduce as rp
from vs_bringup import scenario as sc
from vs_bringup.run import main as vs_run_main


def test_conditions_cover_both_presets_every_experiment_and_variant():
    conds = rp.conditions(["paper", "suite"])
    keys = {(c.preset, c.key, c.variant) for c in conds}
    for p, variants in (("paper", ("no_mff", "mff")), ("suite", ("no_mff", "mff", "mff_ff"))):
        for key in ("e1", "e2_T60", "e2_T40", "e2_T20", "e3"):
            assert {v for pp, k, v in keys if pp == p and k == key} == set(variants), (p, key)
        assert (p, "e2_still", "still") in keys
    assert len(conds) == 2 * 5 + 3 * 5 + 2
    assert not any(c.variant == "mff_ff" for c in conds if c.preset == "paper")  # the paper has no feed-forward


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
    for c in rp.conditions(["paper", "suite"]):
        s = _load(c.argv(2, tmp_path / "x"))  # validates every node parameter against its SPECS
        assert s["seed"] == 2 and s["_preset"] == c.preset
        assert _exe(s, "vs-sim")["realistic"] is True  # both presets: the realistic cameras
        assert _exe(s, "vs-recognition")["ga_preset"] == c.preset
        assert s["mff"] == {"no_mff": "off", "mff": "hand", "mff_ff": "hand_target", "still": "off"}[c.variant]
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


def test_a_dirty_tree_is_refused_in_one_line_before_anything_starts(dirty_repo, tmp_path, capsys):
    out = tmp_path / "runs"
    assert rp.main(["--quick", "--only", "e1", "--out", str(out)], repo=dirty_repo) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "uncommitted changes" in err[0] and "--allow-dirty" in err[0]
    assert not out.exists()  # nothing started
    # the same through vs-run
    assert vs_run_main(["--reproduce", "--quick", "--only", "e1", "--out", str(out), "--dry-run"]) == 0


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
