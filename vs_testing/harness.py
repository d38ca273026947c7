"""Topic-level integration testing of real node processes: ``RosGraph`` (the fixtures are in ``vs_testing.plugin``).

Fixtures (pytest plugin ``vs_harness``):

``ros_graph``
    A ``RosGraph``: its own ``ROS_DOMAIN_ID`` (leased, unique on this machine), localhost discovery,
    ``ROS_LOG_DIR`` in a temp dir, the suite's Fast DDS profile; a test-side rclpy node in its own context;
    every process it started is stopped at teardown — also when the test fails — and the Fast DDS
    shared-memory files are cleaned. It listens to ``/diagnostics`` for the whole test: a node that reports
    a callback failure fails the test at teardown, unless the test said it expects them
    (``ros_graph.expect_callback_failures("vs_servo")``, or with no name: from any node).
``ros_graph_factory``
    Call it to get more graphs in one test (e.g. to show two graphs do not see each other).
``shared_ros_graph``
    One ``RosGraph`` for every test of a class (or of a module, outside classes), started once: for tests that only
    read from the graph or feed one node case after case (a test that kills, restarts or reconfigures a node takes
    ``ros_graph``). Its health is checked when the class is done.

Example::

    def test_states(ros_graph):
        ros_graph.start_node("vs-sim", params={"clock_mode": "realtime"})
        msg = ros_graph.wait_for(TOPICS.joint_states, JointState, lambda m: len(m.position) == 7)

Usable outside pytest too: ``with RosGraph() as g: ...``.
"""

from __future__ import annotations

import os
import subprocess
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from vs_bringup.graph import NodeProcess, ProcessGraph
from vs_bringup.msgtypes import to_dict
from vs_interfaces.contract import TOPICS
from vs_interfaces.contract import qos as contract_qos


def _qos(q):
    return contract_qos(q) if isinstance(q, str) else q


class RosGraph(ProcessGraph):
    """A ``ProcessGraph`` plus an rclpy node in the test process that joins the same graph."""

    def __init__(self, workdir: Path | str | None = None, **kw):
        super().__init__(workdir, **kw)
        import rclpy
        from rclpy.executors import SingleThreadedExecutor

        # The test process joins the graph with the same discovery settings as its nodes.
        for k in ("ROS_AUTOMATIC_DISCOVERY_RANGE", "FASTRTPS_DEFAULT_PROFILES_FILE", "RMW_IMPLEMENTATION"):
            if k in self.env:
                os.environ[k] = self.env[k]
        os.environ.setdefault("ROS_LOG_DIR", str(self.log_dir / "ros"))
        self.context = rclpy.Context()
        from rclpy.signals import SignalHandlerOptions

        rclpy.init(context=self.context, domain_id=self.domain_id, signal_handler_options=SignalHandlerOptions.NO)
        self._closed = False
        self.node = rclpy.create_node(f"vs_test_{self.domain_id}", context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        # every node's health, newest status per node name (see check_health)
        from diagnostic_msgs.msg import DiagnosticArray

        self.health: dict[str, Any] = {}
        self._failures_expected: set[str] | None = set()  # None: from any node
        self._failure_kinds: dict[str, dict[str, int]] = {}  # node -> the exact failures by type it must report
        self.node.create_subscription(DiagnosticArray, TOPICS.diagnostics, self._on_diagnostics, _qos("state"))

    def start_node(self, exe: str, params: dict | None = None, **kw: Any):
        """As ``ProcessGraph.start_node``; a lockstep vs-sim also waits for this test's own node: its start gate can
        only count the subscribers it has discovered, and it could open before discovering the test's (the test
        then missed the first frames on a loaded machine). A test that sets ``startup_wait_for_nodes`` keeps it."""
        if Path(exe).name == "vs-sim" and "startup_wait_for_nodes" not in (params or {}):
            params = {**(params or {}), "startup_wait_for_nodes": [self.node.get_name()]}
        return super().start_node(exe, params, **kw)

    def run_to_exit(self, exe: str, params: dict | None = None, *, name: str, timeout: float = 120.0):
        """Start a node that is expected to exit on its own (e.g. refusing bad parameters) and wait for it; it is
        then taken out of the graph (its exit is the outcome under test, not a dead node), so the graph serves the
        next test. One still running after ``timeout`` s is stopped, and that is a failure."""
        node = self.start_node(exe, params, name=name)
        try:
            node.proc.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            node.stop()
            raise AssertionError(f"{name} ({exe}) still running after {timeout:.0f} s:\n{node.log_tail()}") from None
        finally:
            self.nodes.pop(name, None)
        return node

    # -- health -------------------------------------------------------------------------------------------
    def _on_diagnostics(self, msg) -> None:
        for st in msg.status:
            self.health[st.name] = st

    def expect_callback_failures(self, *node_names: str, kinds: dict[str, int] | None = None) -> None:
        """This test provokes callback failures in these nodes (none named: in any node); teardown accepts them.
        With ``kinds`` (exception type -> count, e.g. ``{"ValueError": 9}``) teardown accepts exactly those of
        each named node and fails on any other or on a different count: a bug that raises on some bad input
        cannot hide among the failures the test provokes on purpose."""
        if not node_names:
            if kinds is not None:
                raise ValueError("kinds needs the node names it applies to")
            self._failures_expected = None
        elif self._failures_expected is not None:
            self._failures_expected.update(node_names)
        if kinds is not None:
            for n in node_names:
                self._failure_kinds[n] = dict(kinds)

    def callback_failures(self) -> dict[str, int]:
        """Callback failures per node, from the newest /diagnostics status of each."""
        out = {}
        for name, st in self.health.items():
            values = {kv.key: kv.value for kv in st.values}
            out[name] = int(values.get("callback_failures", 0))
        return out

    def callback_failure_kinds(self, node: str) -> dict[str, int]:
        """One node's callback failures by exception type (``callback_failure.<type>``), newest /diagnostics."""
        st = self.health.get(node)
        prefix = "callback_failure."
        if st is None:
            return {}
        return {kv.key[len(prefix) :]: int(kv.value) for kv in st.values if kv.key.startswith(prefix)}

    def check_health(self, settle: float = 0.3) -> None:
        """Fail when a node reported callback failures the test did not expect (after ``settle`` s of spinning
        for the newest reports: a node reports within 0.1 s of a failure)."""
        if self.nodes and not self._closed:  # a graph the test closed itself: judge the reports it got at close()
            self.spin_for(settle, check_nodes=False)
        expected = self._failures_expected
        bad = {
            n: c for n, c in self.callback_failures().items() if c > 0 and expected is not None and n not in expected
        }
        if bad:
            lines = [f"{n}: {c} callback failure(s): {self.health[n].message}" for n, c in sorted(bad.items())]
            raise AssertionError(
                "nodes reported callback failures on /diagnostics that the test did not expect "
                "(see each node's log for the traceback; a test that provokes them calls "
                "ros_graph.expect_callback_failures(name)):\n" + "\n".join(lines)
            )
        wrong = {
            n: (want, got)
            for n, want in sorted(self._failure_kinds.items())
            if (got := self.callback_failure_kinds(n)) != want
        }
        if wrong:
            raise AssertionError(
                "nodes reported other callback failures than the test provoked (see each node's log for the "
                "traceback):\n" + "\n".join(f"{n}: expected {w}, reported {g}" for n, (w, g) in wrong.items())
            )

    # -- helpers ------------------------------------------------------------------------------------------
    def _check_nodes(self) -> None:
        dead = self.dead_nodes()
        if dead:
            n = dead[0]
            raise AssertionError(f"node {n.name!r} exited with code {n.returncode} (log {n.log_path}):\n{n.log_tail()}")

    def spin_for(self, seconds: float, *, check_nodes: bool = True) -> None:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.executor.spin_once(timeout_sec=min(0.05, max(0.0, end - time.monotonic())))
            if check_nodes:
                self._check_nodes()

    def spin_until(
        self, predicate: Callable[[], bool], timeout: float = 30.0, *, what: str = "condition", check_nodes: bool = True
    ) -> None:
        end = time.monotonic() + timeout
        while not predicate():
            if time.monotonic() > end:
                raise AssertionError(f"timed out after {timeout:.1f} s waiting for {what}{self._node_summary()}")
            self.executor.spin_once(timeout_sec=0.05)
            if check_nodes:
                self._check_nodes()

    def _node_summary(self) -> str:
        if not self.nodes:
            return ""
        parts = [
            f"\n--- {n.name} ({'alive' if n.alive() else f'exit {n.returncode}'}), {n.log_path}:\n{n.log_tail(15)}"
            for n in self.nodes.values()
        ]
        return "".join(parts)

    def publisher(self, topic: str, msg_type, qos: Any = "command"):
        return self.node.create_publisher(msg_type, topic, _qos(qos))

    def collect(
        self,
        topic: str,
        msg_type,
        *,
        count: int | None = None,
        duration: float | None = None,
        predicate: Callable | None = None,
        timeout: float = 30.0,
        qos: Any = "state",
        check_nodes: bool = True,
    ) -> list:
        """Messages on ``topic`` (matching ``predicate``) until ``count`` arrived or ``duration`` passed.

        With ``count``, fewer than ``count`` messages within ``timeout`` is a test failure."""
        got: list = []
        seen = [0]

        def cb(msg):
            seen[0] += 1
            if predicate is None or predicate(msg):
                got.append(msg)

        sub = self.node.create_subscription(msg_type, topic, cb, _qos(qos))
        try:
            if count is not None:
                try:
                    self.spin_until(
                        lambda: len(got) >= count,
                        timeout,
                        what=f"{count} messages on {topic} (got {len(got)} matching of {seen[0]})",
                        check_nodes=check_nodes,
                    )
                except AssertionError as exc:
                    last = f"\nlast message: {to_dict(got[-1])}" if got else ""
                    raise AssertionError(f"{exc}{last}") from None
            else:
                self.spin_for(duration if duration is not None else timeout, check_nodes=check_nodes)
        finally:
            self.node.destroy_subscription(sub)
        return got[:count] if count is not None else got

    def wait_for(
        self,
        topic: str,
        msg_type,
        predicate: Callable | None = None,
        timeout: float = 30.0,
        qos: Any = "state",
        check_nodes: bool = True,
    ):
        """The first message on ``topic`` matching ``predicate``; a clear failure after ``timeout``."""
        last: list = []
        seen = [0]
        matched: list = []

        def cb(msg):
            seen[0] += 1
            last[:] = [msg]
            if not matched and (predicate is None or predicate(msg)):
                matched.append(msg)

        sub = self.node.create_subscription(msg_type, topic, cb, _qos(qos))
        try:
            try:
                self.spin_until(
                    lambda: bool(matched), timeout, what=f"a matching message on {topic}", check_nodes=check_nodes
                )
            except AssertionError as exc:
                detail = (
                    f"\n{seen[0]} message(s) seen, none matched; last: {to_dict(last[0])}"
                    if seen[0]
                    else f"\nno message at all on {topic}"
                )
                raise AssertionError(f"{exc}{detail}") from None
        finally:
            self.node.destroy_subscription(sub)
        return matched[0]

    def topic_names(self) -> dict[str, list[str]]:
        return dict(self.node.get_topic_names_and_types())

    def close(self) -> None:
        import rclpy

        if self._closed:
            return
        self._closed = True
        try:
            if self.nodes:  # the nodes' newest health reports, for check_health after the close
                try:
                    self.spin_for(0.3, check_nodes=False)
                except Exception:  # noqa: BLE001 - closing must go on
                    pass
            self.executor.shutdown(timeout_sec=1.0)
            self.node.destroy_node()
            rclpy.try_shutdown(context=self.context)
        finally:
            super().close()


def read_mcap_messages(path, *, tolerant: bool = False) -> dict[str, list]:
    """Every message of a recording, by topic, decoded by an independent reader: rosbags' AnyReader (needs
    the MCAP's footer) or, for a recording whose recorder was killed, the suite's TolerantReader with
    mcap-ros2's decoder (scans the flushed chunks)."""
    out: dict[str, list] = {}
    if tolerant:
        from mcap_ros2.decoder import DecoderFactory

        from vs_interfaces.mcap_core import TolerantReader

        factory = DecoderFactory()
        for schema, channel, message in TolerantReader(path).messages():
            out.setdefault(channel.topic, []).append(factory.decoder_for("cdr", schema)(message.data))
        return out
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    with AnyReader([Path(path)], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as reader:
        for conn, _t, raw in reader.messages():
            out.setdefault(conn.topic, []).append(reader.deserialize(raw, conn.msgtype))
    return out


__all__ = ["RosGraph", "NodeProcess", "read_mcap_messages"]
