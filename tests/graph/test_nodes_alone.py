"""Every node runs alone (issue #12.7): each test starts ONE node of the suite, as its README's "Run it alone"
says, gives it only what that section says it needs (nothing, or the input messages a neighbour would send),
and sees its outputs — and its health on /diagnostics (reported, no callback failure)."""

from __future__ import annotations

import signal

import numpy as np
import pytest
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Odometry
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import CameraInfo, Image, JointState

from vs_interfaces.contract import FRAME_CAMERA, FRAME_CAMERA_LEFT, TOPICS, qos
from vs_interfaces.conversions import arrays_to_joint_state, ns_to_stamp, stamp_to_ns
from vs_interfaces.kinematics import Q_E0
from vs_testing import read_mcap_messages
from vs_testing.node_inputs import STARTUP, RecognitionInputs, estimate, healthy, render_e1_start

pytestmark = pytest.mark.graph

S = 1_000_000_000


def collect_all(g, subs: dict[str, tuple], seconds: float) -> dict[str, list]:
    got: dict[str, list] = {k: [] for k in subs}
    handles = [g.node.create_subscription(t, topic, got[k].append, qos(q)) for k, (t, topic, q) in subs.items()]
    g.spin_for(seconds)
    for h in handles:
        g.node.destroy_subscription(h)
    return got


def test_mobile_target_alone_on_the_wall_clock(ros_graph):
    """``vs-mobile-target --ros-args -p profile:=turn -p use_sim_time:=false``: no /clock anywhere, and it
    publishes — its world steps on the wall clock (the turn starts after start_delay)."""
    g = ros_graph
    g.start_node(
        "vs-mobile-target",
        name="target",
        ros_args=["-p", "profile:=turn", "-p", "use_sim_time:=false", "-p", "start_delay:=0.5"],
    )
    first = g.wait_for(TOPICS.mobile_w_T_m, PoseStamped, timeout=STARTUP)
    got = collect_all(
        g,
        {
            "w_T_m": (PoseStamped, TOPICS.mobile_w_T_m, "state"),
            "odom": (Odometry, TOPICS.mobile_odom, "state"),
            "wheels": (JointState, TOPICS.mobile_joint_states, "state"),
            "clock": (Clock, TOPICS.clock, "clock"),
        },
        3.0,
    )
    assert not got["clock"], "nobody publishes /clock in this test"
    assert len(got["w_T_m"]) > 20 and got["odom"] and got["wheels"]
    stamps = [stamp_to_ns(m.header.stamp) for m in got["w_T_m"]]
    assert all(b > a for a, b in zip(stamps, stamps[1:])) and stamps[0] > stamp_to_ns(first.header.stamp)
    assert stamps[-1] - stamps[0] > 1 * S  # wall-clock stamps (system time), ~100 Hz over 3 s
    # the robot turns: its heading (the marker's orientation) changed after the 0.5 s start delay
    q0, q1 = first.pose.orientation, got["w_T_m"][-1].pose.orientation
    dot = abs(q0.x * q1.x + q0.y * q1.y + q0.z * q1.z + q0.w * q1.w)
    assert dot < 0.99999, "the marker pose did not change: the world is not stepping"
    assert any(abs(m.twist.twist.angular.z) > 1e-3 for m in got["odom"])
    healthy(g, "vs_mobile_target")


def test_sim_alone_publishes_frame_zero_until_answered(ros_graph):
    """``vs-sim`` (lockstep, the default) alone: frame 0 on every output, re-published while nothing answers."""
    g = ros_graph
    g.start_node("vs-sim", name="sim")
    first = g.wait_for(TOPICS.left_image, Image, timeout=STARTUP, qos="sensor")
    assert stamp_to_ns(first.header.stamp) == 0 and first.header.frame_id == FRAME_CAMERA_LEFT
    got = collect_all(
        g,
        {
            "left": (Image, TOPICS.left_image, "sensor"),
            "right": (Image, TOPICS.right_image, "sensor"),
            "info": (CameraInfo, TOPICS.left_info, "sensor"),
            "frame_js": (JointState, TOPICS.frame_joint_states, "sensor"),
            "clock": (Clock, TOPICS.clock, "clock"),
        },
        2.5,
    )
    for k, msgs in got.items():
        assert msgs, f"nothing on {k}"
    stamps = {stamp_to_ns(m.clock if k == "clock" else m.header.stamp) for k, msgs in got.items() for m in msgs}
    assert stamps == {0}  # lockstep: sim time stands still at frame 0 until a command answers it
    assert len(got["left"]) >= 2  # re-published every startup_republish_period (1 s)
    healthy(g, "vs_sim")


def test_servo_alone_answers_an_estimate(ros_graph):
    """``vs-servo`` alone: one estimate and the frame joint state of its frame in, one command out (no /clock)."""
    from vs_interfaces.msg import PoseEstimate, ServoStatus

    g = ros_graph
    g.start_node("vs-servo", name="servo")
    pub_est = g.publisher(TOPICS.pose_estimate, PoseEstimate, "state")
    pub_js = g.publisher(TOPICS.frame_joint_states, JointState, "sensor")
    commands: list = []
    g.node.create_subscription(JointState, TOPICS.joint_command, commands.append, qos("command"))
    status: list = []
    g.node.create_subscription(ServoStatus, TOPICS.servo_status, status.append, qos("state"))
    g.spin_until(
        lambda: pub_est.get_subscription_count() > 0 and pub_js.get_subscription_count() > 0,
        STARTUP,
        what="vs-servo's subscriptions",
    )
    g.spin_for(1.0)
    t = 2 * S
    pub_js.publish(arrays_to_joint_state(ns_to_stamp(t), position=Q_E0, velocity=np.zeros(7), effort=np.zeros(7)))
    g.spin_for(0.2)
    est = estimate(t)
    pub_est.publish(est)
    g.spin_until(lambda: commands and status, 30, what="the command answering the estimate")
    cmd = commands[0]
    assert stamp_to_ns(cmd.header.stamp) == t and len(cmd.velocity) == 7
    assert np.all(np.isfinite(cmd.velocity)) and np.abs(cmd.velocity).max() > 0  # E1 start != goal: it moves
    healthy(g, "vs_servo")


def test_recognition_alone_estimates_a_rendered_pair(ros_graph):
    """``vs-recognition`` alone: camera infos, a stereo pair and its frame joint state in, an estimate out."""
    from vs_interfaces.msg import PoseEstimate

    rig, (left, right) = render_e1_start()
    g = ros_graph
    g.start_node("vs-recognition", name="rec")
    inp = RecognitionInputs(g, rig, left, right)
    estimates: list = []
    g.node.create_subscription(PoseEstimate, TOPICS.pose_estimate, estimates.append, qos("state"))
    inp.wait_subscribed()
    t = S
    inp.infos(t)
    inp.pubs["js"].publish(arrays_to_joint_state(ns_to_stamp(t), position=Q_E0, velocity=np.zeros(7)))
    g.spin_for(0.2)
    li, ri = inp.images(t)
    inp.pubs["left"].publish(li)
    inp.pubs["right"].publish(ri)
    g.spin_until(lambda: estimates, 60, what="the estimate of the pair")
    e = estimates[0]
    assert stamp_to_ns(e.header.stamp) == t and e.header.frame_id == FRAME_CAMERA and np.isfinite(e.fitness)
    healthy(g, "vs_recognition")


def test_recorder_alone_records_its_own_health(ros_graph, tmp_path):
    """``vs-record --ros-args -p output:=run.mcap`` alone: an MCAP with (at least) its own /diagnostics."""
    g = ros_graph
    out = tmp_path / "alone.mcap"
    rec = g.start_node("vs-record", params={"output": str(out), "flush_interval": 0.2}, name="recorder")
    healthy(g, "vs_record", timeout=STARTUP)
    g.spin_for(2.0)
    rec.signal(signal.SIGINT)
    assert rec.proc.wait(timeout=30) == 0, rec.log_tail()
    diags = read_mcap_messages(out)[TOPICS.diagnostics]
    assert any(s.name == "vs_record" for m in diags for s in m.status)
