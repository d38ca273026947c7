"""The tiers (vs_testing.tiers): where a test is and what it uses give its markers, every name in DOC_CHECKS is a
test defined once, and a test that is marked neither ``process`` nor ``graph`` cannot start a process (it fails,
also when it catches the error)."""

from __future__ import annotations

import ast
import os
import subprocess
from pathlib import Path

import pytest

from vs_testing import tiers

TESTS = Path(__file__).resolve().parents[1]


@pytest.mark.parametrize(
    "where, fixtures, name, marks",
    [
        ("unit/test_x.py", ["tmp_path"], "test_a", set()),
        ("graph/test_x.py", ["tmp_path"], "test_a", {"graph"}),  # a graph test that runs vs-run itself
        ("unit/test_x.py", ["ros_graph", "ros_graph_factory", "tmp_path"], "test_a", {"graph"}),
        ("unit/test_x.py", ["ros_graph_factory"], "test_a", {"graph"}),  # e.g. through a fixture of its own
        ("docs/test_x.py", [], "test_a", {"docs"}),
        ("unit/test_results_doc.py", [], "test_results_md_is_what_results_json_builds", {"docs"}),
    ],
)
def test_markers_follow_the_directory_the_fixtures_and_the_doc_checks(where, fixtures, name, marks):
    assert tiers.tier_markers(TESTS / where, TESTS, fixtures, name) == marks


def test_every_doc_check_is_a_test_defined_once():
    defined: dict[str, list[str]] = {}
    for path in sorted(TESTS.rglob("test_*.py")):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.FunctionDef) and node.name in tiers.DOC_CHECKS:
                defined.setdefault(node.name, []).append(str(path.relative_to(TESTS)))
    assert {n: p for n, p in defined.items() if len(p) > 1} == {}
    assert sorted(tiers.DOC_CHECKS - set(defined)) == []


class _Item:
    """What tiers.guarded reads of a pytest item."""

    def __init__(self, *marks: str):
        self.nodeid, self.stash, self._marks = "tests/unit/test_x.py::test_a", pytest.Stash(), marks

    def get_closest_marker(self, name):
        return name if name in self._marks else None


def _phase(item, body):
    """Run ``body`` as one guarded phase of ``item``; what the phase raised at its end (None if nothing)."""
    g = tiers.guarded(item)
    next(g)
    body()
    try:
        g.send(None)
    except StopIteration:
        return None
    except tiers.ProcessStarted as exc:
        return exc
    raise AssertionError("guarded yielded twice")


def test_this_unmarked_test_cannot_start_a_process(request):
    """tests/conftest.py wires the guard in: here, in an unmarked test, each way of starting one raises."""
    started = request.node.stash[tiers.STARTED]
    try:
        with pytest.raises(tiers.ProcessStarted, match="marked neither `process` nor `graph`.*mark it"):
            subprocess.run(["true"], check=False)
        with pytest.raises(tiers.ProcessStarted, match=r"\(true\)"):
            os.system("true")
        with pytest.raises(tiers.ProcessStarted):
            os.posix_spawnp("true", ["true"], dict(os.environ))
        assert started == ["true", "true", "true"]
    finally:
        started.clear()  # what this test provoked on purpose: its own phase must not fail for it


def test_a_test_that_catches_the_error_still_fails():
    def swallow():
        try:
            subprocess.run(["git", "--version"], check=False)
        except Exception:  # noqa: BLE001 - what code under test might do
            pass

    exc = _phase(_Item(), swallow)
    assert exc is not None and "git --version" in str(exc) and "caught the error" in str(exc)


def test_a_test_marked_process_or_graph_is_left_alone():
    """Its phases run with every way of starting a process as it was (here: this unmarked test's own guard)."""
    before = [getattr(owner, name) for owner, name in tiers._starters()]
    for mark in ("process", "graph"):
        assert tiers.allowed_to_start_processes(_Item(mark))
        g = tiers.guarded(_Item(mark))
        next(g)
        assert [getattr(owner, name) for owner, name in tiers._starters()] == before
        with pytest.raises(StopIteration):
            g.send(None)
    assert not tiers.allowed_to_start_processes(_Item())
