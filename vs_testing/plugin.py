"""The pytest plugin ``vs_harness`` (entry point ``pytest11``): fixtures for topic-level tests.

Loading the plugin changes nothing in the pytest process (no environment variable, no import of rclpy): only a
test that uses ``ros_graph`` / ``ros_graph_factory`` / ``shared_ros_graph`` gets the suite's DDS settings
(``dds_environment()``) and the variables its ``RosGraph`` sets, and the fixture puts the environment back as it
was at teardown (``shared_ros_graph``: after the last test of its class or module).
"""

from __future__ import annotations

import os
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import pytest

from vs_interfaces.runtime import dds_environment


def pytest_configure(config: pytest.Config) -> None:
    config.addinivalue_line("markers", "graph: topic-level test that starts real node processes")


def _restore_environment(before: dict[str, str]) -> None:
    for key in [k for k in os.environ if k not in before]:
        del os.environ[key]
    for key, value in before.items():
        if os.environ.get(key) != value:
            os.environ[key] = value


@contextmanager
def graph_scope(workdir: Path) -> Iterator[Callable[..., Any]]:
    """The suite's DDS environment, and a maker of ``RosGraph``s under ``workdir``; on the way out every graph it
    made is health-checked (a node's unexpected callback failure raises) and closed, and the environment restored."""
    from .harness import RosGraph

    before = dict(os.environ)
    os.environ.update(dds_environment())
    graphs: list[RosGraph] = []

    def make(**kw: Any) -> RosGraph:
        g = RosGraph(workdir / f"graph{len(graphs)}", **kw)
        graphs.append(g)
        return g

    unhealthy: list[AssertionError] = []
    try:
        yield make
    finally:
        try:
            for g in reversed(graphs):
                try:
                    g.check_health()  # a node's unexpected callback failure fails the test
                except AssertionError as exc:
                    unhealthy.append(exc)
                finally:
                    g.close()
        finally:
            _restore_environment(before)
    if unhealthy:
        raise unhealthy[0]


@pytest.fixture
def ros_graph_factory(tmp_path) -> Iterator[Callable[..., Any]]:
    with graph_scope(tmp_path) as make:
        yield make


@pytest.fixture
def ros_graph(ros_graph_factory):
    return ros_graph_factory()


@pytest.fixture(scope="class")
def shared_ros_graph(tmp_path_factory) -> Iterator[Any]:
    """One ``RosGraph`` for every test of a class (of a module, for tests outside a class), started once: for
    tests that only read from the graph or that feed one node case after case. Its health is checked when the
    class is done (a failure is reported at the last test's teardown); a test that kills, restarts or
    reconfigures a node takes ``ros_graph``."""
    with graph_scope(tmp_path_factory.mktemp("shared_graph")) as make:
        yield make()
