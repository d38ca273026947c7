"""vs_interfaces.provenance: the record every figure file carries."""

import json
import subprocess

from vs_interfaces import provenance as pv


def test_write_result_records_commit_load_and_figures(tmp_path):
    with pv.LoadSampler(period=0.01) as load:
        figures = {"median_ms": 1.5, "n": 3}
    path = pv.write_result(tmp_path / "sub" / "r.json", figures, load=load, command=["bench.py", "--x"])
    doc = json.loads(path.read_text())
    assert doc["figures"] == figures
    p = doc["provenance"]
    head = subprocess.run(
        ["git", "-C", str(pv.REPO), "rev-parse", "HEAD"], capture_output=True, text=True
    ).stdout.strip()
    assert p["git_commit"] == head
    assert isinstance(p["git_dirty"], bool)
    assert p["command"] == "bench.py --x"
    assert p["cores"] >= 1 and len(p["loadavg"]) == 3
    assert set(p["load"]) == {"before", "during_mean", "during_max", "quiet"}
    assert "commit " + head[:10] in pv.provenance_line(doc)


def test_quiet_is_a_fraction_of_the_cores():
    assert pv.quiet(0.4, cores=2)
    assert not pv.quiet(0.6, cores=2)
    assert not pv.quiet(2.0, cores=2)


def test_git_state_outside_a_repository(tmp_path):
    assert pv.git_state(tmp_path) == {"git_commit": "unknown", "git_dirty": None}
    assert pv.git_commit(tmp_path) == "unknown"


def test_a_tree_that_changes_during_the_run_is_recorded(tmp_path, monkeypatch):
    states = iter([{"git_commit": "a" * 40, "git_dirty": False}])
    monkeypatch.setattr(
        pv, "git_state", lambda repo=pv.REPO: next(states, {"git_commit": "b" * 40, "git_dirty": False})
    )
    with pv.LoadSampler(period=0.01) as load:
        pass
    doc = json.loads(pv.write_result(tmp_path / "r.json", {"x": 1}, load=load).read_text())
    assert doc["provenance"]["git_commit"] == "a" * 40
    assert doc["provenance"]["tree_changed_during_run"] is True
