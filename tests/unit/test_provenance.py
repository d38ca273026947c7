"""vs_interfaces.provenance: the record every figure file carries."""

import json
import subprocess

import pytest

from vs_interfaces import provenance as pv


@pytest.mark.process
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


@pytest.mark.process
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


def test_replace_block_replaces_only_between_the_markers(tmp_path):
    doc = tmp_path / "README.md"
    doc.write_text("# T\n\nbefore\n<!-- x:begin -->\nold\nlines\n<!-- x:end -->\nafter\n")
    assert pv.replace_block(doc, "x", "| new |")
    assert doc.read_text() == "# T\n\nbefore\n<!-- x:begin -->\n| new |\n<!-- x:end -->\nafter\n"
    # the same body again: nothing to change, the file is not rewritten
    mtime = doc.stat().st_mtime_ns
    assert not pv.replace_block(doc, "x", "| new |")
    assert doc.stat().st_mtime_ns == mtime


def test_replace_block_custom_markers_and_append():
    markers = ("<!-- BEGIN t: generated -->", "<!-- END t -->")
    text = "a\n<!-- BEGIN t: generated -->\nold\n<!-- END t -->\nb"
    assert pv.replace_block_text(text, "t", "new", markers=markers) == (
        "a\n<!-- BEGIN t: generated -->\nnew\n<!-- END t -->\nb"
    )
    assert pv.replace_block_text("a\n\n\n", "y", "body", missing="append") == (
        "a\n\n<!-- y:begin -->\nbody\n<!-- y:end -->\n"
    )


@pytest.mark.parametrize(
    "text, why",
    [
        ("no markers at all\n", "are missing"),
        ("<!-- x:begin -->\nonly the begin\n", "found 1 times, <!-- x:end --> 0 times"),
        ("only the end\n<!-- x:end -->\n", "found 0 times"),
        ("<!-- x:begin -->\n<!-- x:end -->\n<!-- x:begin -->\n<!-- x:end -->\n", "found 2 times"),
        ("<!-- x:end -->\n<!-- x:begin -->\n", "comes before"),
    ],
)
def test_replace_block_refuses_missing_or_broken_markers(tmp_path, text, why):
    doc = tmp_path / "doc.md"
    doc.write_text(text)
    with pytest.raises(pv.DocsBlockError, match=why) as err:
        pv.replace_block(doc, "x", "body")
    assert str(doc) in str(err.value)
    assert doc.read_text() == text  # nothing written
    # append mode appends only when both markers are absent; a broken pair still raises
    if why != "are missing":
        with pytest.raises(pv.DocsBlockError):
            pv.replace_block_text(text, "x", "body", missing="append")


@pytest.mark.process
def test_generated_outputs_do_not_make_the_tree_dirty(tmp_path):
    """make bench writes results and docs script after script: they must not mark the next script's figures as
    measured on uncommitted code; a code change still does."""
    repo = tmp_path / "repo"
    (repo / "benchmarks" / "results").mkdir(parents=True)
    (repo / "docs").mkdir()
    files = {"code.py": "x = 1\n", "docs/a.md": "a\n", "benchmarks/results/r.json": "{}\n"}
    for name, text in files.items():
        (repo / name).write_text(text)
    for cmd in (["init", "-q"], ["add", "."], ["-c", "user.email=t@t", "-c", "user.name=t", "commit", "-qm", "x"]):
        subprocess.run(["git", "-C", str(repo), *cmd], check=True, capture_output=True)
    assert pv.git_state(repo)["git_dirty"] is False
    (repo / "docs" / "a.md").write_text("changed\n")
    (repo / "benchmarks" / "results" / "r.json").write_text('{"a": 1}\n')
    assert pv.git_state(repo)["git_dirty"] is False
    (repo / "code.py").write_text("x = 2\n")
    assert pv.git_state(repo)["git_dirty"] is True


def test_wait_until_quiet_waits_for_the_load_average_and_gives_up_at_its_bound(monkeypatch):
    from vs_interfaces import provenance

    loads = iter([5.0, 3.0, 0.1])
    monkeypatch.setattr(provenance.os, "getloadavg", lambda: (next(loads, 0.1), 0.0, 0.0))
    monkeypatch.setattr(provenance.os, "cpu_count", lambda: 2)
    slept: list[float] = []
    monkeypatch.setattr(provenance.time, "sleep", slept.append)
    provenance.wait_until_quiet(60.0, poll_s=1.0)
    assert slept == [1.0, 1.0]  # two loaded readings, then quiet
    monkeypatch.setattr(provenance.os, "getloadavg", lambda: (9.0, 0.0, 0.0))
    t = iter([0.0, 10.0, 20.0, 30.0, 30.0])
    monkeypatch.setattr(provenance.time, "monotonic", lambda: next(t))
    assert provenance.wait_until_quiet(25.0) == 30.0  # never quiet: returns once the bound has passed
