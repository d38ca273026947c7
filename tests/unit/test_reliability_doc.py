"""The make-test run records (scripts/test_runs.py) are parsed and rendered (scripts/reliability_doc.py) as they
say (that docs/RELIABILITY.md is what the script generates: tests/docs/test_reliability_md.py)."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]


def _script(name: str):
    spec = importlib.util.spec_from_file_location(name, REPO / "scripts" / f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_junit_counts(tmp_path):
    xml = tmp_path / "j.xml"
    xml.write_text(
        '<testsuites><testsuite name="pytest">'
        '<testcase classname="tests.unit.test_a" name="test_ok"/>'
        '<testcase classname="tests.unit.test_a" name="test_bad"><failure message="x"/></testcase>'
        '<testcase classname="tests.graph.test_b" name="test_err"><error message="y"/></testcase>'
        '<testcase classname="tests.graph.test_b" name="test_skip"><skipped message="z"/></testcase>'
        "</testsuite></testsuites>"
    )
    c = _script("test_runs").junit_counts(xml)
    assert (c["passed"], c["failed"], c["errors"], c["skipped"]) == (1, 1, 1, 1)
    assert c["failed_ids"] == ["tests.unit.test_a::test_bad", "tests.graph.test_b::test_err"]


def test_runs_table_counts_consecutive_passes_per_commit_and_leaves_subsets_out(tmp_path):
    doc = _script("reliability_doc")
    run = dict(commit="a" * 40, date="2026-12-15T06:00:00+00:00", hog=0, pytest_args="-q", rc=0, ok=True)
    counts = dict(passed=300, failed=0, errors=0, skipped=2, failed_ids=[], duration_s=900.0)
    runs = [
        {**run, **counts},
        {**run, **counts, "rc": 1, "ok": False, "failed": 1, "failed_ids": ["t::x"]},
        {**run, **counts},
        {**run, **counts},
        {**run, **counts, "hog": 2},
        {**run, **counts, "pytest_args": "tests/unit -q"},
    ]
    path = tmp_path / "runs.json"
    path.write_text(json.dumps({"provenance": {}, "figures": {"runs": runs}}))
    doc.REPO = tmp_path
    text = doc.test_runs_block(path)
    assert text.count("\n| ") == len(runs)  # one row per record
    assert "no hog: 4 full runs, 3 passed, longest run of consecutive passes 2." in text
    assert "with a CPU hog: 1 full runs, 1 passed, longest run of consecutive passes 1." in text
    assert "`t::x`" in text
    assert doc.longest_streak([True, True, False, True]) == 2 and doc.longest_streak([]) == 0


def test_the_fresh_clone_runs_without_this_venvs_ros_bootstrap(monkeypatch):
    """Inherited, LD_LIBRARY_PATH + _ROS_WHEELS_BOOTSTRAP_COMPLETE made a python3.12 clone load this 3.11 venv's
    ROS libraries (a crash in every node); the clone's make must get an environment without them."""
    monkeypatch.setenv("LD_LIBRARY_PATH", "/some/venv/lib")
    monkeypatch.setenv("_ROS_WHEELS_BOOTSTRAP_COMPLETE", "1")
    monkeypatch.setenv("HOME", "/root")
    env = _script("test_runs").clean_env()
    assert "LD_LIBRARY_PATH" not in env and "_ROS_WHEELS_BOOTSTRAP_COMPLETE" not in env
    assert env["HOME"] == "/root"
