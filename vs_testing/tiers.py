"""The suite's test tiers: which tests ``make test-fast``, ``make test``, ``make test-long`` and ``make check-docs``
run, decided by markers that this module sets itself (tests/conftest.py imports its hooks).

Markers (registered in pyproject.toml):

``graph``
    The test starts node processes (through the harness or vs-run): every test under tests/graph/, and every test
    anywhere that uses the ``ros_graph`` / ``ros_graph_factory`` / ``shared_ros_graph`` fixtures (directly or
    through another fixture).
``process``
    The test starts a process that is not a node graph (git, a script, ``python -c``); the test says so. A test
    with neither ``process`` nor ``graph`` that starts a process fails, in every tier, naming what it started (the
    ways Python starts a process are blocked while it runs: ``os.fork``, ``os.system``, ``os.posix_spawn``,
    ``subprocess`` and ``multiprocessing`` through ``_posixsubprocess.fork_exec``) -- also when the test caught the
    error.
``docs``
    The test checks the repository's documents, generated tables, golden files or tool configuration against the
    code: every test under tests/docs/, and the tests named in ``DOC_CHECKS``. They run under ``make check-docs``
    (which ``make lint`` runs), not under ``make test``.
``slow`` (set by the test)
    Longer than a few seconds: in ``make test``, not in ``make test-fast``.
``long`` (set by the test)
    Minutes-long reliability runs: ``make test-long`` only.

The tiers are the Makefile's ``-m`` expressions: ``make test-fast`` = the pure cores (not graph, process, docs,
long or slow); ``make test`` = everything but long and docs; ``make test-long`` = long; ``make check-docs`` = docs.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import pytest

GRAPH_FIXTURES = frozenset({"ros_graph", "ros_graph_factory", "shared_ros_graph"})
#: Document checks in modules that do not carry the ``docs`` marker themselves (by test function name; each name
#: is defined once under tests/, tests/unit/test_tiers.py checks it).
DOC_CHECKS = frozenset(
    {
        # docs/RESULTS.md, README's results table, DEVIATIONS.md and the results / benchmark files they are built
        # from (in the results-document modules tests/unit/test_results_*.py, whose other tests check the builder on
        # made-up results)
        "test_results_json_derived_sections_are_up_to_date",
        "test_results_md_is_what_results_json_builds",
        "test_results_md_states_no_number_results_json_lacks",
        "test_the_number_check_catches_a_hand_typed_number",
        "test_template_states_no_literal_number",
        "test_readme_results_table_is_results_md_s",
        "test_header_states_the_commits_and_dirty_runs",
        "test_every_cause_cites_an_existing_benchmark_with_provenance",
        "test_paper_numbers_are_vs_interfaces_paper",
        "test_deviations_md_is_generated_from_its_json",
        "test_the_fresh_ga_benchmark_still_shows_what_the_paper_ga_cause_says",
    }
)


def tier_markers(path: Path, tests_root: Path, fixturenames: Any, name: str) -> set[str]:
    """The markers a test gets from where it is and what it uses (``name``: its function's name)."""
    parts = path.relative_to(tests_root).parts if path.is_relative_to(tests_root) else ()
    marks = set()
    if parts[:1] == ("graph",) or GRAPH_FIXTURES & set(fixturenames):
        marks.add("graph")
    if parts[:1] == ("docs",) or name in DOC_CHECKS:
        marks.add("docs")
    return marks


def mark_items(items: list[pytest.Item], tests_root: Path) -> None:
    for item in items:
        name = getattr(item, "originalname", item.name)
        for m in sorted(tier_markers(Path(item.path), tests_root, getattr(item, "fixturenames", ()), name)):
            if item.get_closest_marker(m) is None:
                item.add_marker(m)


# -- a test that starts a process without saying so ----------------------------------------------------------
class ProcessStarted(RuntimeError):
    """Raised where a test that is marked neither ``process`` nor ``graph`` starts a process."""


STARTED = pytest.StashKey[list[str]]()


def _starters() -> list[tuple[Any, str]]:
    import _posixsubprocess  # type: ignore[import-not-found]
    import subprocess

    names = ("fork", "forkpty", "system", "posix_spawn", "posix_spawnp")
    # subprocess holds its own reference to fork_exec (multiprocessing looks it up on _posixsubprocess)
    held = [(subprocess, "_fork_exec")] if getattr(subprocess, "_fork_exec", None) is not None else []
    return [(os, n) for n in names if hasattr(os, n)] + [(_posixsubprocess, "fork_exec"), *held]


def _describe(name: str, args: tuple[Any, ...]) -> str:
    if name in ("fork_exec", "_fork_exec", "posix_spawn", "posix_spawnp") and len(args) > 1:
        argv = args[1] if name.startswith("posix_spawn") else args[0]
        return " ".join(os.fsdecode(a) for a in argv) if isinstance(argv, list | tuple) else repr(argv)
    if name == "system" and args:
        return str(args[0])
    return f"os.{name}()"


def allowed_to_start_processes(item: pytest.Item) -> bool:
    return item.get_closest_marker("process") is not None or item.get_closest_marker("graph") is not None


@contextmanager
def forbid_processes(item: pytest.Item) -> Iterator[list[str]]:
    """While inside, every way of starting a process raises ``ProcessStarted`` and is recorded in the item's stash."""
    started = item.stash.setdefault(STARTED, [])

    def blocked(name: str) -> Callable[..., Any]:
        def start(*args: Any, **kw: Any) -> Any:
            what = _describe(name, args)
            started.append(what)
            raise ProcessStarted(
                f"{item.nodeid} started a process ({what}) but is marked neither `process` nor `graph`: mark it "
                "@pytest.mark.process (it then leaves make test-fast), or keep the test free of processes"
            )

        return start

    saved = [(owner, name, getattr(owner, name)) for owner, name in _starters()]
    for owner, name, _orig in saved:
        setattr(owner, name, blocked(name))
    try:
        yield started
    finally:
        for owner, name, orig in saved:
            setattr(owner, name, orig)


def guarded(item: pytest.Item) -> Iterator[None]:
    """The body of the setup / call / teardown wrappers: run the phase with processes forbidden, and fail it when
    it started one (also when the test caught ``ProcessStarted``)."""
    if allowed_to_start_processes(item):
        return (yield)
    with forbid_processes(item) as started:
        n = len(started)
        result = yield
    if len(started) > n:
        raise ProcessStarted(
            f"{item.nodeid} started a process ({', '.join(started[n:])}) and caught the error; mark it "
            "@pytest.mark.process"
        )
    return result


# -- hooks (tests/conftest.py imports them) ----------------------------------------------------------------------
def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    mark_items(items, Path(config.rootpath) / "tests")


@pytest.hookimpl(wrapper=True)
def pytest_runtest_setup(item: pytest.Item) -> Iterator[None]:
    return (yield from guarded(item))


@pytest.hookimpl(wrapper=True)
def pytest_runtest_call(item: pytest.Item) -> Iterator[None]:
    return (yield from guarded(item))


@pytest.hookimpl(wrapper=True)
def pytest_runtest_teardown(item: pytest.Item) -> Iterator[None]:
    return (yield from guarded(item))
