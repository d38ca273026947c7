"""vs-record: MCAP in the ROS 2 profile, readable by independent readers, robust to SIGINT and SIGKILL."""

import json
import signal

import pytest
from std_msgs.msg import String

from vs_testing import read_mcap_messages

pytestmark = pytest.mark.graph


def _start_talkers(g):
    g.start_node(
        "vs-topic",
        args=[
            "pub",
            "/servo/status",
            "vs_interfaces/msg/ServoStatus",
            "{state: 1, message: holding, q_dot_d: [0.0, 0.1], velocity_scale: 0.5}",
            "--rate",
            "20",
        ],
        name="status_talker",
    )
    g.start_node(
        "vs-topic", args=["pub", "/custom/chatter", "std_msgs/msg/String", "{data: hi}", "--rate", "20"], name="chatter"
    )


def test_record_and_read_back_with_rosbags_and_mcap_ros2(ros_graph, tmp_path):
    from vs_interfaces.msg import ServoStatus

    out = tmp_path / "run.mcap"
    _start_talkers(ros_graph)
    rec = ros_graph.start_node(
        "vs-record",
        params={
            "output": str(out),
            "topics": ["/servo/status", "/custom/chatter"],
            "flush_interval": 0.2,
            "metadata_json": json.dumps({"scenario": "unit", "seed": 7}),
        },
        name="recorder",
    )
    ros_graph.wait_for("/servo/status", ServoStatus, timeout=60)
    ros_graph.wait_for("/custom/chatter", String, timeout=60)
    ros_graph.spin_for(2.0)
    rec.signal(signal.SIGINT)
    assert rec.proc.wait(timeout=30) == 0, rec.log_tail()

    msgs = read_mcap_messages(out)
    assert msgs["/servo/status"][0].state == 1
    assert msgs["/servo/status"][0].message == "holding"
    assert list(msgs["/servo/status"][0].q_dot_d) == [0.0, 0.1]
    assert msgs["/custom/chatter"][0].data == "hi"

    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    with open(out, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        header = reader.get_header()
        assert header.profile == "ros2"
        summary = reader.get_summary()
        assert {s.encoding for s in summary.schemas.values()} == {"ros2msg"}
        assert {c.message_encoding for c in summary.channels.values()} == {"cdr"}
        assert summary.statistics.chunk_count >= 1
        meta = {m.name: m.metadata for m in reader.iter_metadata()}
        assert meta["run"]["scenario"] == "unit" and meta["run"]["seed"] == "7"
        assert "pybullet" in meta["versions"]
        n = sum(1 for _ in reader.iter_decoded_messages(topics=["/servo/status"]))
        assert n == len(msgs["/servo/status"])
        # publish time (source) and log time (receive) are both kept and ordered sensibly
        for _s, _c, m in reader.iter_messages(topics=["/custom/chatter"]):
            assert 0 < m.publish_time <= m.log_time


def test_hard_kill_keeps_flushed_chunks_readable(ros_graph, tmp_path):
    from vs_interfaces.msg import ServoStatus

    out = tmp_path / "killed.mcap"
    _start_talkers(ros_graph)
    rec = ros_graph.start_node(
        "vs-record", params={"output": str(out), "topics": ["/servo/status"], "flush_interval": 0.2}, name="recorder"
    )
    ros_graph.wait_for("/servo/status", ServoStatus, timeout=60)
    # from the moment the recorder says it has matched the talker (its own report, transient local)
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

    from vs_bringup.recorder import MATCHED_TOPIC

    ros_graph.wait_for(
        MATCHED_TOPIC,
        String,
        lambda m: json.loads(m.data)["matched"].get("/servo/status", 0) >= 1,
        timeout=60,
        qos=QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL),
    )
    ros_graph.spin_for(3.0)
    rec.signal(signal.SIGKILL)
    rec.proc.wait(timeout=10)

    from mcap_ros2.decoder import DecoderFactory

    from vs_interfaces.mcap_core import TolerantReader

    reader = TolerantReader(out)  # no summary or footer: scan the file's records until it ends
    factory = DecoderFactory()
    n = 0
    for schema, _channel, message in reader.messages():
        assert factory.decoder_for("cdr", schema)(message.data).state == 1
        n += 1
    assert reader.truncated  # no summary, no footer: the file ends where the kill left it
    # 3 s at 20 Hz after the match, flushed every 0.2 s: the file holds them but the last unflushed 0.2 s (at least 2 s
    # of messages is asked, so that a talker slowed by a loaded machine still passes)
    assert n >= 40, f"only {n} messages readable after the kill"


def test_bad_parameters_refused(ros_graph):
    rec = ros_graph.start_node("vs-record", params={"output": "", "images": "some"}, name="recorder")
    assert rec.proc.wait(timeout=60) == 2
    assert "refusing to start" in rec.log_tail()
