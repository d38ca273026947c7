"""Synthetic MCAP recordings with known errors (written through the recorder's McapSink) for the analysis tests."""

import copy

import numpy as np
import pinocchio as pin
from rclpy.serialization import serialize_message
from rosgraph_msgs.msg import Clock

from vs_interfaces.contract import TOPIC_TYPES, TOPICS, W_T_E0
from vs_interfaces.conversions import ns_to_stamp, se3_to_pose_stamped
from vs_interfaces.mcap_core import McapSink
from vs_interfaces.msg import PoseEstimate
from vs_interfaces.se3 import as_se3, psi_to_se3, se3_to_psi

FRAME_NS = 33_333_333
N = 300  # 10 s at 30 fps


def known_error(k: int) -> np.ndarray:
    """Δψ at frame k: 20 mm / 0.02 until 2 s, then a constant small error (settled)."""
    t = k * FRAME_NS * 1e-9
    if t < 2.0:
        return np.array([0.020, -0.020, 0.010, 0.02, 0.0, -0.01])
    return np.array([0.003, -0.001, 0.002, 0.001, -0.002, 0.0005])


def write_synthetic(path, n=N, close=True, skip_topic=None, repeat_first=0, first=0, reverse=False):
    """Frames ``first`` .. ``n - 1`` of the synthetic run (``close=False``: flushed, no footer: a killed recorder;
    ``reverse``: schemas and channels registered in the reverse order, so numbered differently)."""
    sink = McapSink(path, flush_interval=0.0)
    topics = [
        TOPICS.gt_w_T_c,
        TOPICS.gt_w_T_m,
        TOPICS.servo_active_goal,
        TOPICS.pose_estimate,
        TOPICS.clock,
        TOPICS.gt_c_T_m,
    ]
    for t in reversed(topics) if reverse else topics:
        if t != skip_topic:
            sink.add_channel(t, TOPIC_TYPES[t])
    w_T_m = pin.SE3(pin.utils.rotate("z", 0.1), np.array([1.8, 0.05, 0.45])) * as_se3(
        np.array([[0, 0, 1, 0], [-1, 0, 0, 0], [0, -1, 0, 0], [0, 0, 0, 1.0]])
    )
    cd_T_m = psi_to_se3([0.0, 0.010, 0.900, 0.0, 0.0, 0.0])
    e0_T_w = as_se3(W_T_E0).inverse()
    for k in range(first, n):
        ns = k * FRAME_NS
        stamp = ns_to_stamp(ns)
        psi_d = se3_to_psi(e0_T_w * w_T_m * cd_T_m.inverse())
        psi_a = psi_d - known_error(k)
        w_T_c = as_se3(W_T_E0) * psi_to_se3(psi_a)
        msgs = {
            TOPICS.gt_w_T_c: se3_to_pose_stamped(w_T_c, stamp, "world"),
            TOPICS.gt_w_T_m: se3_to_pose_stamped(w_T_m, stamp, "world"),
            TOPICS.servo_active_goal: se3_to_pose_stamped(cd_T_m, stamp, "camera"),
            TOPICS.gt_c_T_m: se3_to_pose_stamped(w_T_c.inverse() * w_T_m, stamp, "camera"),
        }
        est = PoseEstimate()
        est.header.stamp = stamp
        est.pose = copy.deepcopy(msgs[TOPICS.gt_c_T_m].pose)
        est.pose.position.x += 0.004  # a known 4 mm recognition error along x
        est.fitness = 0.8 if k % 2 else 1.0
        est.valid = True
        msgs[TOPICS.pose_estimate] = est
        clock = Clock()
        clock.clock = stamp
        msgs[TOPICS.clock] = clock
        for topic, m in msgs.items():
            if topic != skip_topic:
                sink.write(topic, serialize_message(m), ns + 1000, ns)
        for r in range(repeat_first if k == first else 0):  # the first frame published again (lockstep start-up)
            again = copy.deepcopy(est)
            again.fitness = 0.0  # a later copy: the analysis must keep the first
            for topic, m in {**msgs, TOPICS.pose_estimate: again}.items():
                if topic != skip_topic and topic != TOPICS.clock:
                    sink.write(topic, serialize_message(m), ns + 2000 + r, ns)
    if close:
        sink.close()
    else:
        sink.flush()
    return path
