"""vs-topic info (publishers, subscribers, QoS) and bw (bandwidth) against publishers of known QoS and size, and
Ctrl-C ending echo. The tests share one graph (each its own topic): vs-topic only reads from it."""

import subprocess
import sys
import time
from pathlib import Path

import pytest
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import String

pytestmark = [pytest.mark.graph]

VS_TOPIC = str(Path(sys.executable).parent / "vs-topic")


def _run_spinning(g, args, timeout=60):
    """Run vs-topic in the graph while the test node spins (it publishes and must answer discovery)."""
    proc = subprocess.Popen([VS_TOPIC, *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=g.env)
    end = time.monotonic() + timeout
    while proc.poll() is None and time.monotonic() < end:
        g.spin_for(0.1)
    if proc.poll() is None:
        proc.kill()
    out, err = proc.communicate()
    return proc.returncode, out, err


def test_info_lists_publisher_subscriber_and_their_qos(shared_ros_graph):
    g = shared_ros_graph
    latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
    pub = g.node.create_publisher(String, "/info_me", latched)
    pub.publish(String(data="x"))
    g.node.create_subscription(
        String, "/info_me", lambda m: None, QoSProfile(depth=7, reliability=ReliabilityPolicy.BEST_EFFORT)
    )
    code, out, err = _run_spinning(g, ["info", "/info_me", "--wait", "3"])
    assert code == 0, err
    assert "Type: std_msgs/msg/String" in out
    assert "Publisher count: 1" in out and "Subscription count: 1" in out
    pub_part, sub_part = out.split("Subscription count")
    assert "Durability: TRANSIENT_LOCAL" in pub_part and "Reliability: RELIABLE" in pub_part
    assert "Reliability: BEST_EFFORT" in sub_part and "Durability: VOLATILE" in sub_part


def test_bw_measures_the_serialized_size(shared_ros_graph):
    g = shared_ros_graph
    pub = g.node.create_publisher(String, "/bw_me", QoSProfile(depth=10))
    payload = "a" * 1000  # CDR: 4 encapsulation + 4 length + 1000 + NUL, padded
    timer = g.node.create_timer(0.05, lambda: pub.publish(String(data=payload)))
    try:
        code, out, err = _run_spinning(
            g, ["bw", "/bw_me", "--type", "std_msgs/msg/String", "--window", "3", "--count", "1"]
        )
    finally:
        g.node.destroy_timer(timer)  # the graph serves the module's next tests
    assert code == 0, err
    line = out.strip().splitlines()[-1]
    assert line.startswith("/bw_me: ") and "messages" in line
    assert "mean 1.01 KB, min 1.01 KB, max 1.01 KB" in line, line


def test_ctrl_c_ends_echo_cleanly_while_messages_arrive(shared_ros_graph):
    """Ctrl-C is how a user ends ``vs-topic echo``; it lands while messages are being taken (a 200 Hz flood), so
    it must end the loop at a safe point (vs_bringup/interrupt.py): exit 0, no traceback, five times in a row."""
    import os
    import signal

    g = shared_ros_graph
    pub = g.node.create_publisher(String, "/echo_me", QoSProfile(depth=10))
    g.node.create_timer(0.005, lambda: pub.publish(String(data="x" * 100)))
    for _ in range(5):
        proc = subprocess.Popen(
            [VS_TOPIC, "echo", "/echo_me", "--type", "std_msgs/msg/String"],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            env=g.env,
        )
        seen = ""
        end = time.monotonic() + 30
        while '"data"' not in seen and time.monotonic() < end:  # echoing: it takes messages now
            g.spin_for(0.1)
            seen += os.read(proc.stdout.fileno(), 65536).decode() if _readable(proc.stdout) else ""
        assert '"data"' in seen, "vs-topic echo printed nothing within 30 s"
        proc.send_signal(signal.SIGINT)
        end = time.monotonic() + 30
        while proc.poll() is None and time.monotonic() < end:
            g.spin_for(0.1)
        if proc.poll() is None:
            proc.kill()
        _, err = proc.communicate()
        assert proc.returncode == 0, err
        assert "Traceback" not in err, err


def _readable(f) -> bool:
    import select

    return bool(select.select([f], [], [], 0)[0])
