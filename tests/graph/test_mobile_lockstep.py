"""vs-sim + vs-mobile-target in lockstep (marker_source:=topic): the test process is the instant responder
(a zero command answering each frame, stamped with the frame's stamp). The marker vs_sim renders is the
robot's pose for exactly the frame time, the marker seen by the camera turns as the profile says, and two
identical runs give identical poses."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest
from geometry_msgs.msg import PoseStamped
from sensor_msgs.msg import JointState

from vs_interfaces.contract import JOINT_NAMES, R_T_M, TOPICS, qos
from vs_interfaces.conversions import pose_to_se3, stamp_to_ns

pytestmark = pytest.mark.graph

FRAMES = 75  # 2.5 s of sim time at 30 fps
DELAY, PERIOD, AMP_DEG = 0.5, 8.0, 8.0
POSES = (TOPICS.mobile_w_T_m, TOPICS.gt_w_T_m, TOPICS.gt_c_T_m, TOPICS.gt_w_T_c)


def _exact(m: PoseStamped) -> tuple:
    p, q = m.pose.position, m.pose.orientation
    return (p.x, p.y, p.z, q.x, q.y, q.z, q.w)


def run_lockstep(g) -> dict[str, dict[int, PoseStamped]]:
    """Start both nodes in graph ``g``, answer FRAMES frames with q̇_d = 0, return the poses by stamp."""
    got: dict[str, dict[int, PoseStamped]] = {t: {} for t in POSES}
    frames: list[int] = []
    subs = [
        g.node.create_subscription(
            PoseStamped, t, (lambda t: lambda m: got[t].setdefault(stamp_to_ns(m.header.stamp), m))(t), qos("state")
        )
        for t in POSES
    ]
    cmd = g.publisher(TOPICS.joint_command, JointState, "command")

    def answer(frame: JointState):
        stamp = stamp_to_ns(frame.header.stamp)
        if frames and stamp <= frames[-1]:
            return  # frame 0 re-published at start-up: answered once
        frames.append(stamp)
        if len(frames) > FRAMES:
            return
        reply = JointState()
        reply.header.stamp = frame.header.stamp
        reply.name = list(JOINT_NAMES)
        reply.velocity = [0.0] * len(JOINT_NAMES)
        cmd.publish(reply)

    subs.append(g.node.create_subscription(JointState, TOPICS.frame_joint_states, answer, qos("sensor")))
    g.start_node(
        "vs-mobile-target",
        name="mobile",
        params={"profile": "turn", "start_delay": DELAY, "turn_period": PERIOD, "turn_amplitude_deg": AMP_DEG},
    )
    # the test's own subscriptions must hear the robot's very first pose (stamp 0): start the sim only once the
    # robot's publisher is in the graph, and let the sim's start gate wait for the robot node too
    g.spin_until(
        lambda: g.node.count_publishers(TOPICS.mobile_w_T_m) >= 1,
        timeout=120,
        what=f"the robot's publisher on {TOPICS.mobile_w_T_m}",
    )
    g.start_node(
        "vs-sim",
        name="sim",
        params={"clock_mode": "lockstep", "marker_source": "topic", "startup_wait_for_nodes": ["vs_mobile_target"]},
    )
    g.spin_until(
        lambda: len(frames) >= FRAMES and all(frames[FRAMES - 1] in got[t] for t in POSES),
        timeout=240,
        what=f"{FRAMES} lockstep frames with their poses",
    )
    for s in subs:
        g.node.destroy_subscription(s)
    g.stop()
    return {t: {k: v for k, v in d.items() if k <= frames[FRAMES - 1]} for t, d in got.items()}, frames[:FRAMES]


def test_lockstep_marker_turns_as_the_profile_says_and_runs_repeat_exactly(ros_graph_factory):
    poses, frames = run_lockstep(ros_graph_factory())
    assert frames[:3] == [0, 33_333_333, 66_666_667]  # vs_sim's frame times: round(k·10⁹/30) ns
    amp = math.radians(AMP_DEG)
    w_T_r0 = pin.SE3(np.eye(3), np.array([1.938, 0.0, 0.0]))
    errs, seen_yaw = [], []
    c0_R_m = pose_to_se3(poses[TOPICS.gt_c_T_m][0].pose).rotation
    for t in frames:
        mine = pose_to_se3(poses[TOPICS.mobile_w_T_m][t].pose)
        rendered = pose_to_se3(poses[TOPICS.gt_w_T_m][t].pose)
        # vs_sim rendered frame t with the robot's marker pose for exactly t
        assert np.allclose(rendered.homogeneous, mine.homogeneous, atol=1e-12), t
        ts = t * 1e-9
        theta_d = amp * math.sin(2 * math.pi * (ts - DELAY) / PERIOD) if ts >= DELAY else 0.0
        w_T_m_d = w_T_r0 * pin.SE3(pin.utils.rotate("z", theta_d), np.zeros(3)) * pin.SE3(R_T_M)  # Eq. 24-25
        w_T_c = pose_to_se3(poses[TOPICS.gt_w_T_c][t].pose)
        c_T_m = pose_to_se3(poses[TOPICS.gt_c_T_m][t].pose)
        c_T_m_d = w_T_c.inverse() * w_T_m_d
        errs.append(math.degrees(np.linalg.norm(pin.log3(c_T_m_d.rotation.T @ c_T_m.rotation))))
        # the turn about z_R shows in the camera as a rotation about -y_C (the camera looks along x_R)
        rel = c0_R_m.T @ c_T_m.rotation
        seen_yaw.append(math.degrees(-math.atan2(rel[0, 2], rel[2, 2])))
    # predicted lag of the robot's loop at the peak rate (6.3 deg/s): 0.53 deg
    assert max(errs) < 1.0, max(errs)
    assert max(seen_yaw) > 0.9 * AMP_DEG * math.sin(2 * math.pi * (frames[-1] * 1e-9 - DELAY) / PERIOD)
    assert abs(seen_yaw[int(DELAY * 30) - 1]) < 0.05  # still before the start delay

    again, frames2 = run_lockstep(ros_graph_factory())
    assert frames2 == frames
    for topic in (TOPICS.mobile_w_T_m, TOPICS.gt_c_T_m):
        assert [_exact(again[topic][t]) for t in frames] == [_exact(poses[topic][t]) for t in frames], topic
