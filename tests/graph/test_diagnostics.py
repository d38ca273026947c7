"""/diagnostics (issue #12.6): a callback that raises is counted, reported as ERROR with its count, recorded in
the MCAP, and the node keeps serving; the harness fails a test whose nodes report failures it did not expect.

Nothing is killed: ``fault_inject_raise:=/clock`` makes vs-mobile-target's /clock callback raise on every
message (the documented fault-injection parameter of every node, ``vs_interfaces.health.HEALTH_SPECS``).
"""

from __future__ import annotations

import signal

import pytest
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseStamped
from rosgraph_msgs.msg import Clock

from vs_interfaces.contract import TOPICS, qos
from vs_interfaces.conversions import ns_to_stamp
from vs_testing import read_mcap_messages

pytestmark = pytest.mark.graph

STARTUP = 120.0  # s: generous, the machine is shared
N_CLOCKS = 7
OK, ERROR = 0, 2


def level(status) -> int:
    """The level as an int (rclpy gives bytes, rosbags an int)."""
    return status.level[0] if isinstance(status.level, bytes) else int(status.level)


def values(status) -> dict[str, str]:
    return {kv.key: kv.value for kv in status.values}


def status_of(msg: DiagnosticArray, name: str):
    return next((s for s in msg.status if s.name == name), None)


def _recorded_ok(path, name: str) -> bool:
    """Whether the (still growing) recording at ``path`` holds an OK report of node ``name``."""
    from rclpy.serialization import deserialize_message

    from vs_interfaces.mcap_core import TolerantReader

    if not path.exists():
        return False
    for _schema, channel, m in TolerantReader(path).messages():
        if channel.topic == TOPICS.diagnostics:
            s = status_of(deserialize_message(m.data, DiagnosticArray), name)
            if s is not None and level(s) == OK:
                return True
    return False


def test_raising_callback_is_error_with_its_count_on_diagnostics_and_in_the_mcap(ros_graph, tmp_path):
    g = ros_graph
    out = tmp_path / "diag.mcap"
    rec = g.start_node("vs-record", params={"output": str(out), "flush_interval": 0.2}, name="recorder")
    target = g.start_node(
        "vs-mobile-target", params={"profile": "turn", "fault_inject_raise": TOPICS.clock}, name="target"
    )
    # healthy first: OK, no failures (both nodes report)
    ok = g.wait_for(
        TOPICS.diagnostics, DiagnosticArray, lambda m: status_of(m, "vs_mobile_target") is not None, STARTUP
    )
    st = status_of(ok, "vs_mobile_target")
    assert level(st) == OK and values(st)["callback_failures"] == "0", st
    g.wait_for(TOPICS.diagnostics, DiagnosticArray, lambda m: status_of(m, "vs_record") is not None, STARTUP)
    # the recorder matches the target's /diagnostics on its own time: the fault starts once the file holds an OK
    g.spin_until(lambda: _recorded_ok(out, "vs_mobile_target"), STARTUP, what="the recording to hold an OK report")
    pub = g.publisher(TOPICS.clock, Clock, "clock")

    def all_matched():  # every /clock subscription in the graph (the target's among them) matched to us
        subs = g.node.get_subscriptions_info_by_topic(TOPICS.clock)
        return any(i.node_name == "vs_mobile_target" for i in subs) and pub.get_subscription_count() >= len(subs)

    g.spin_until(all_matched, STARTUP, what="the target subscribed to /clock and matched")
    g.spin_for(0.5)
    published: list = []
    poses = g.node.create_subscription(PoseStamped, TOPICS.mobile_w_T_m, published.append, qos("state"))
    for k in range(N_CLOCKS):
        msg = Clock()
        msg.clock = ns_to_stamp((k + 1) * 10_000_000)
        pub.publish(msg)
        g.spin_for(0.05)

    def error_with_all(m):
        s = status_of(m, "vs_mobile_target")
        return s is not None and level(s) == ERROR and values(s)["callback_failures"] == str(N_CLOCKS)

    err = status_of(g.wait_for(TOPICS.diagnostics, DiagnosticArray, error_with_all, 30), "vs_mobile_target")
    v = values(err)
    assert v["callback_failure.RuntimeError"] == str(N_CLOCKS)
    assert f"{N_CLOCKS} in all (RuntimeError x{N_CLOCKS})" in err.message
    assert target.alive() and not published  # alive, and the failing callback published nothing
    g.node.destroy_subscription(poses)
    # the harness notices: a test that did not expect this fails at teardown ...
    with pytest.raises(AssertionError, match=r"vs_mobile_target: 7 callback failure\(s\)"):
        g.check_health()
    g.expect_callback_failures("vs_mobile_target")  # ... this one does
    g.check_health()
    # logged once with its traceback, then throttled (7 failures within far less than the 5 s period)
    log = target.log_path.read_text()
    assert log.count("[callback:RuntimeError]") == 1 and "Traceback (most recent call last)" in log
    assert "fault injected by fault_inject_raise:=/clock" in log

    g.spin_for(1.5)  # one more report of the recorder's own
    rec.signal(signal.SIGINT)
    assert rec.proc.wait(timeout=30) == 0, rec.log_tail()
    recorded = read_mcap_messages(out)[TOPICS.diagnostics]
    target_statuses = [s for m in recorded for s in m.status if s.name == "vs_mobile_target"]
    assert level(target_statuses[0]) == OK
    errors = [s for s in target_statuses if level(s) == ERROR]
    assert errors and values(errors[-1])["callback_failures"] == str(N_CLOCKS)
    assert any(s.name == "vs_record" for m in recorded for s in m.status)
