"""vs-run sweep: the sweep file, its grid, the run names and commands, the summary over seeds (no processes)."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from vs_bringup import sweep as sw
from vs_bringup.run import main as vs_run_main

REPO = Path(__file__).resolve().parents[2]


def _file(tmp_path: Path, text: str) -> Path:
    p = tmp_path / "s.yaml"
    p.write_text(text)
    return p


def test_the_grid_is_every_combination_and_off_stays_the_word(tmp_path):
    s = sw.load_sweep(
        _file(
            tmp_path,
            "name: g\nscenario: e1_step\nmff: [off, hand]\nset: {duration: 3}\n"
            "grid:\n  nodes.recognition.params.population: [50, 100]\nseeds: [1, 2, 1]\n",
        )
    )
    assert s.seeds == (1, 2)  # a seed twice would share a folder
    conds = s.conditions()
    assert conds == [
        {"mff": "off", "nodes.recognition.params.population": 50},
        {"mff": "off", "nodes.recognition.params.population": 100},
        {"mff": "hand", "nodes.recognition.params.population": 50},
        {"mff": "hand", "nodes.recognition.params.population": 100},
    ]
    jobs = sw.plan(s, tmp_path / "out")
    assert len(jobs) == 8 and len({j.out for j in jobs}) == 8
    j = jobs[0]
    assert j.name == "mff-off_population-50-seed1" and j.out == tmp_path / "out" / j.name and j.mff == "off"
    assert j.argv == [
        "vs-run", "e1_step", "--mff", "off", "--set", "seed=1", "--set", "duration=3",
        "--set", "nodes.recognition.params.population=50", "--out", str(j.out), "--quiet",
    ]  # fmt: skip
    assert jobs[-1].mff == "hand"


def test_no_grid_is_one_condition_and_the_scenario_gives_the_mff(tmp_path):
    s = sw.load_sweep(_file(tmp_path, "scenario: e1_step\nseeds: [3]\n"))
    assert s.name == "s" and s.conditions() == [{}]
    (j,) = sw.plan(s, tmp_path)
    assert j.name == "base-seed3" and j.mff == "hand"  # e1_step's own MFF setting, as vs-run records it


def test_keys_joined_by_a_comma_are_one_axis_set_together(tmp_path):
    s = sw.load_sweep(
        _file(tmp_path, "scenario: e1_step\ngrid:\n  nodes.servo.params.k_vp,nodes.servo.params.k_vo: [0.0, 0.2]\n")
    )
    assert len(s.conditions()) == 2
    j = sw.plan(s, tmp_path)[1]
    assert j.name == "k_vp-k_vo-0.2-seed1"
    sets = [j.argv[i + 1] for i, a in enumerate(j.argv) if a == "--set"]
    assert sets == ["seed=1", "nodes.servo.params.k_vp=0.2", "nodes.servo.params.k_vo=0.2"]
    with pytest.raises(sw.SweepError, match="both in 'set' and in the grid"):
        sw.load_sweep(_file(tmp_path, "scenario: e1_step\nset: {duration: 2}\ngrid: {'a.k,duration': [3]}\n"))


def test_clashing_short_labels_use_the_whole_key():
    lab = sw.labels({"nodes.a.params.k": [1], "nodes.b.params.k": [2], "duration": [3]})
    assert lab == {
        "nodes.a.params.k": "nodes.a.params.k",
        "nodes.b.params.k": "nodes.b.params.k",
        "duration": "duration",
    }


@pytest.mark.parametrize(
    ("text", "says"),
    [
        ("scenario: e1_step\ngrids: {}\n", "unknown key(s) grids"),
        ("grid: {}\n", "'scenario'"),
        ("scenario: e1_step\ngrid: {duration: 3}\n", "grid.duration must be a non-empty list"),
        ("scenario: e1_step\ngrid: {mff: [off]}\n", "is a vs-run option"),
        ("scenario: e1_step\ngrid: {duration: [3, 3]}\n", "duration lists a value twice"),
        ("scenario: e1_step\nset: {duration: 2}\ngrid: {duration: [3]}\n", "both in 'set' and in the grid"),
        ("scenario: e1_step\nseeds: one\n", "'seeds' must be a non-empty list"),
        ("scenario: e1_step\nname: a/b\n", "letters, digits"),
        ("- a\n", "a sweep is a mapping"),
        ("scenario: [\n", "is not YAML"),
    ],
)
def test_a_bad_sweep_file_is_refused_naming_the_key(tmp_path, text, says):
    with pytest.raises(sw.SweepError, match=None) as err:
        sw.load_sweep(_file(tmp_path, text))
    assert says in str(err.value)


def test_a_bad_sweep_file_exits_2_in_one_line_before_anything_runs(tmp_path, capsys):
    out = tmp_path / "out"
    assert vs_run_main(["sweep", str(_file(tmp_path, "grid: {}\n")), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("vs-run sweep:") and "'scenario'" in err[0]
    assert not out.exists()


def test_sweep_is_a_vs_run_command_and_dry_run_prints_each_run(tmp_path, capsys):
    f = _file(tmp_path, "scenario: e1_step\ngrid: {duration: [2, 3]}\nseeds: [1, 2]\n")
    for first in ("sweep", "--sweep"):
        assert vs_run_main([first, str(f), "--dry-run", "--out", str(tmp_path)]) == 0
        lines = capsys.readouterr().out.strip().splitlines()
        assert len(lines) == 4 and all(ln.startswith("vs-run e1_step ") for ln in lines)
    assert vs_run_main(["sweep", str(f), "--dry-run", "--seeds", "7", "--out", str(tmp_path)]) == 0
    assert all("seed=7" in ln for ln in capsys.readouterr().out.strip().splitlines())


def test_the_shipped_sweep_files_load():
    files = sorted((REPO / "sweeps").glob("*.yaml"))
    assert files
    for f in files:
        assert sw.plan(sw.load_sweep(f), Path("/nonexistent"))


def test_summary_gives_mean_std_and_a_t_interval_over_seeds():
    st = sw.summary_stat([1.0, 2.0, 3.0, None])
    assert (st["n"], st["missing"], st["mean"], st["std"]) == (3, 1, 2.0, 1.0)
    half = 4.302653 * 1.0 / math.sqrt(3)  # Student's t, 2 degrees of freedom
    assert st["ci95"] == pytest.approx([2.0 - half, 2.0 + half])
    one = sw.summary_stat([5.0])
    assert one["mean"] == 5.0 and one["std"] is None and one["ci95"] is None
    assert sw.summary_stat([None])["mean"] is None
    assert sw.figure({"a": {"b": 2}}, "a.b") == 2.0 and sw.figure({"a": {"b": True}}, "a.b") is None
    assert sw.figure({"a": 1}, "a.b") is None and sw.figure({}, "x") is None


def test_summary_table_has_a_row_per_condition():
    s = sw.Sweep("t", "e1_step", {}, {}, {"duration": [2, 3]}, (1, 2), ("fitness_mean", "settling.all_s"))
    runs = [
        {"condition": "duration-2", "fitness_mean": 0.8, "settling": {"all_s": 4.0}},
        {"condition": "duration-2", "fitness_mean": 0.9, "settling": {"all_s": None}},
        {"condition": "duration-3", "fitness_mean": 0.7, "settling": {}},
    ]
    rows = sw.summary_table(s, runs).splitlines()
    assert rows[0] == "| condition | runs | fitness_mean | settling.all_s |"
    assert rows[2].startswith("| duration-2 | 2 | 0.8500 ± 0.0707 [") and rows[2].endswith("| 4.0000 (1 without) |")
    assert rows[3] == "| duration-3 | 1 | 0.7000 | — |"


@pytest.mark.process
def test_an_unreachable_scheduler_is_one_line_and_exit_2(tmp_path, capsys, monkeypatch):
    from vs_bringup import executor

    monkeypatch.setattr(executor, "CONNECT_TIMEOUT_S", 1.0)
    f = _file(tmp_path, "scenario: e1_step\nset: {duration: 1}\n")
    out = tmp_path / "out"
    rc = sw.main([str(f), "--scheduler", "tcp://127.0.0.1:9", "--out", str(out), "--allow-dirty"])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and "cannot reach the Dask scheduler tcp://127.0.0.1:9" in err[0]
    assert not (out / "s" / "base-seed1").exists()  # nothing ran
