"""Foundation: custom messages across processes, graph isolation, image transport, clean teardown."""

import sys

import pytest
from sensor_msgs.msg import Image
from std_msgs.msg import String

from vs_bringup.graph import fastdds_shm_files, leaked_shm_files
from vs_testing import RosGraph

pytestmark = pytest.mark.graph


def test_pose_estimate_across_processes(ros_graph):
    from vs_interfaces.msg import PoseEstimate

    ros_graph.start_node(
        "vs-topic",
        args=[
            "pub",
            "/test/pose_estimate",
            "vs_interfaces/msg/PoseEstimate",
            "{fitness: 0.91, generation: 7, valid: true, mff_applied: true, estimator: ga, pose: {position: {z: 0.9}}}",
            "--rate",
            "10",
        ],
        name="talker",
    )
    msg = ros_graph.wait_for("/test/pose_estimate", PoseEstimate, lambda m: m.generation == 7, timeout=60)
    assert msg.fitness == pytest.approx(0.91)
    assert msg.valid and msg.mff_applied and msg.estimator == "ga"
    assert msg.pose.position.z == pytest.approx(0.9)


def test_two_graphs_do_not_see_each_other(ros_graph_factory):
    a, b = ros_graph_factory(), ros_graph_factory()
    assert a.domain_id != b.domain_id
    a.start_node(
        "vs-topic", args=["pub", "/chatter", "std_msgs/msg/String", "{data: graph-a}", "--rate", "20"], name="talker_a"
    )
    # graph A's observer hears its talker ...
    got = a.wait_for("/chatter", String, timeout=60)
    assert got.data == "graph-a"
    # ... while graph B, started at the same time, hears nothing in the same period
    heard_in_b = b.collect("/chatter", String, duration=3.0)
    assert heard_in_b == []
    assert "/chatter" not in b.topic_names()


def test_two_640x480_streams_at_30hz_lose_no_frame_best_effort(ros_graph):
    """Two rgb8 640x480 streams at 30 Hz between two processes, best-effort reader: nothing lost
    (the suite's Fast DDS profile makes the shared-memory segment large enough)."""
    from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy

    count = 90
    seen = {"/stream/left": set(), "/stream/right": set()}
    qos = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=30, reliability=ReliabilityPolicy.BEST_EFFORT)
    subs = [
        ros_graph.node.create_subscription(Image, t, (lambda t: lambda m: seen[t].add(int(m.header.frame_id)))(t), qos)
        for t in seen
    ]
    ros_graph.start_node(
        sys.executable,
        args=["-m", "vs_bringup.stream_test", "--size", "640x480", "--rate", "30", "--count", str(count)],
        name="streamer",
    )
    ros_graph.spin_until(
        lambda: not ros_graph.nodes["streamer"].alive(), timeout=120, what="the streamer to finish", check_nodes=False
    )
    ros_graph.spin_for(0.5, check_nodes=False)
    assert ros_graph.nodes["streamer"].returncode == 0, ros_graph.nodes["streamer"].log_tail()
    for t, s in seen.items():
        assert s == set(range(count)), f"{t}: lost frames {sorted(set(range(count)) - s)}"
    for s in subs:
        ros_graph.node.destroy_subscription(s)


def test_teardown_leaves_no_process_and_no_shm(tmp_path):
    before = fastdds_shm_files()
    g = RosGraph(tmp_path / "g")
    node = g.start_node("vs-topic", args=["pub", "/x", "std_msgs/msg/String", "{data: x}", "--rate", "50"])
    g.wait_for("/x", String, timeout=60)
    pid = node.proc.pid
    g.close()
    import os

    assert node.returncode is not None
    with pytest.raises(ProcessLookupError):
        os.kill(pid, 0)
    assert leaked_shm_files(before) == set()


def test_harness_reports_dead_node_with_its_log(ros_graph):
    node = ros_graph.start_node("vs-topic", args=["pub", "/x", "no_such_pkg/msg/Nope"], name="broken")
    with pytest.raises(AssertionError, match="node 'broken' exited with code 2"):
        ros_graph.wait_for("/x", String, timeout=60)
    assert "unknown message type" in node.log_tail()
