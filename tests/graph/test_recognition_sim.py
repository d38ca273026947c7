"""vs-sim + vs-recognition as real processes in lockstep: the test plays the servo, answering every
PoseEstimate at once with a command stamped like it (q̇_d = 0 for a still hand, or a hand sweep), so
vs-sim advances frame by frame whatever the machine's load. Checked against vs-sim's ground truth."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from geometry_msgs.msg import PoseStamped
from sensor_msgs.msg import Image, JointState

from vs_interfaces.contract import FRAME_CAMERA, JOINT_NAMES, TOPICS, qos
from vs_interfaces.conversions import joint_state_to_arrays, pose_to_se3, stamp_to_ns
from vs_interfaces.kinematics import ArmKinematics
from vs_interfaces.msg import PoseEstimate
from vs_interfaces.se3 import se3_to_psi

pytestmark = pytest.mark.graph

STARTUP = 120.0  # s: generous, the machine is shared


class Servo:
    """Answers each estimate stamped t_k with q̇_d = velocity(k, q(t_k)) stamped t_k; records everything."""

    def __init__(self, g, velocity=None):
        self.g, self.velocity = g, velocity
        n = g.node
        self.estimates: dict[int, PoseEstimate] = {}
        self.truth: dict[int, pin.SE3] = {}
        self.frames: dict[int, np.ndarray] = {}
        self.answers: dict[int, np.ndarray] = {}
        self.pub = n.create_publisher(JointState, TOPICS.joint_command, qos("command"))
        n.create_subscription(PoseEstimate, TOPICS.pose_estimate, self._on_estimate, qos("state"))
        n.create_subscription(
            PoseStamped,
            TOPICS.gt_c_T_m,
            lambda m: self.truth.setdefault(stamp_to_ns(m.header.stamp), pose_to_se3(m.pose)),
            qos("state"),
        )
        n.create_subscription(JointState, TOPICS.frame_joint_states, self._on_frame, qos("sensor"))

    def _on_frame(self, m):
        self.frames[stamp_to_ns(m.header.stamp)] = joint_state_to_arrays(m, fields=("position",))["position"]

    def _on_estimate(self, m: PoseEstimate):
        t = stamp_to_ns(m.header.stamp)
        if t not in self.estimates:  # a repeat (vs-sim re-sent the frame) is answered again, the same way
            self.estimates[t] = m
            k = len(self.estimates) - 1
            self.answers[t] = (
                np.zeros(7) if self.velocity is None or t not in self.frames else self.velocity(k, self.frames[t])
            )
        cmd = JointState(name=list(JOINT_NAMES), velocity=[float(v) for v in self.answers[t]])
        cmd.header.stamp = m.header.stamp
        self.pub.publish(cmd)

    def run(self, n_frames, timeout=STARTUP):
        self.g.spin_until(
            lambda: len(self.estimates) >= n_frames, timeout, what=f"{n_frames} estimates (got {len(self.estimates)})"
        )
        self.g.spin_for(0.3)  # let the last ground-truth messages arrive
        return sorted(self.estimates)[:n_frames]

    def errors(self, t):
        est, gt = pose_to_se3(self.estimates[t].pose), self.truth[t]
        pos = np.linalg.norm(est.translation - gt.translation)
        ang = np.degrees(np.linalg.norm(pin.log3(gt.rotation.T @ est.rotation)))
        return pos, ang, se3_to_psi(est) - se3_to_psi(gt)


def test_still_target_an_estimate_for_every_frame_and_converged_to_ground_truth(ros_graph):
    ros_graph.start_node("vs-sim", name="sim")  # lockstep, still marker at E1's start
    ros_graph.start_node("vs-recognition", name="rec")
    servo = Servo(ros_graph)
    stamps = servo.run(90)
    period = np.diff(stamps)
    np.testing.assert_allclose(period, 1e9 / 30.0, atol=1.0)  # every frame, none skipped
    ests = [servo.estimates[t] for t in stamps]
    assert [e.generation for e in ests] == list(range(90))  # one generation per pair
    assert all(e.header.frame_id == FRAME_CAMERA and e.estimator == "ga" and e.dropped_frames == 0 for e in ests)
    assert all(e.mff_applied for e in ests[1:]) and not ests[0].mff_applied
    late = stamps[60:]
    errs = np.array([servo.errors(t)[:2] for t in late])
    assert np.all(errs[:, 0] < 0.012) and np.all(errs[:, 1] < 2.0), errs
    assert np.median(errs[:, 0]) < 0.006
    assert all(servo.estimates[t].valid and servo.estimates[t].fitness >= 0.85 for t in late)


def test_baseline_estimator_through_the_node_with_the_debug_image(ros_graph):
    ros_graph.start_node("vs-sim", name="sim")
    ros_graph.start_node("vs-recognition", params={"estimator": "baseline", "debug_image": True}, name="rec")
    debug = []
    ros_graph.node.create_subscription(Image, TOPICS.recognition_debug, debug.append, qos("sensor"))
    servo = Servo(ros_graph)
    stamps = servo.run(10)
    assert debug and (debug[-1].width, debug[-1].height, debug[-1].encoding) == (320, 240, "rgb8")
    # the node publishes a frame's estimate before its debug image, but over two topics (two readers): the test
    # may take the image first (a fresh-clone CI run did); the estimate of that stamp must arrive too
    t_debug = stamp_to_ns(debug[-1].header.stamp)
    ros_graph.spin_until(lambda: t_debug in servo.estimates, 30.0, what=f"the estimate stamped {t_debug} ns")
    for t in stamps:
        e = servo.estimates[t]
        pos, ang, _ = servo.errors(t)
        assert e.estimator == "baseline" and e.valid and not e.mff_applied and e.fitness > 0.85
        assert pos < 0.005 and ang < 1.0


def test_moving_hand_mff_keeps_the_estimate_where_the_plain_ga_lags(ros_graph_factory):
    """60 still frames to converge, then the hand sweeps (0.1 m/s along x_C while turning 10°/s towards the
    marker); with MFF the error stays at the still-camera level, without it the GA lags behind."""
    kin = ArmKinematics()

    def sweep(k, q):
        if k < 60:
            return np.zeros(7)
        R = kin.w_T_c(q).rotation
        twist = np.concatenate([R @ np.array([0.1, 0.0, 0.0]), R @ np.array([0.0, -np.radians(10.0), 0.0])])
        return np.linalg.pinv(kin.w_J_c(q)) @ twist

    result = {}
    for mff in (True, False):
        g = ros_graph_factory()
        g.start_node("vs-sim", name="sim")
        g.start_node("vs-recognition", params={"mff": mff}, name="rec")
        servo = Servo(g, sweep)
        stamps = servo.run(110)
        moving = stamps[70:]  # 10 frames after the sweep began (the amplifier has reached the speed)
        errs = np.array([servo.errors(t)[0] for t in moving])
        fits = np.array([servo.estimates[t].fitness for t in moving])
        assert all(servo.estimates[t].mff_applied == mff for t in moving)
        result[mff] = (float(np.median(errs)), float(fits.mean()))
        g.close()
    (e_on, f_on), (e_off, f_off) = result[True], result[False]
    assert e_on < 0.008 and f_on > 0.85, result
    assert e_on < 0.6 * e_off and f_on > f_off + 0.03, result


def test_realtime_frames_faster_than_the_ga_newest_wins_no_backlog(ros_graph):
    """vs-sim in realtime (30 fps wall) and a GA made slow on purpose (population 20000, tens of ms per
    generation): the node serves the newest pair, counts the skipped ones, and never builds a backlog."""
    ros_graph.start_node("vs-sim", params={"clock_mode": "realtime"}, name="sim")
    ros_graph.start_node("vs-recognition", params={"population": 20000, "elite": 50}, name="rec")
    ros_graph.wait_for(TOPICS.pose_estimate, PoseEstimate, timeout=STARTUP)
    # as many estimates as the test needs, however fast this machine is (a fixed window made it speed-dependent)
    got: list = []
    sub = ros_graph.node.create_subscription(PoseEstimate, TOPICS.pose_estimate, got.append, qos("state"))
    ros_graph.spin_until(lambda: len(got) >= 12, timeout=240, what="12 estimates")
    ros_graph.node.destroy_subscription(sub)
    got = got[1:]  # the first may predate the subscription's match
    stamps = np.array([stamp_to_ns(m.header.stamp) for m in got])
    assert np.all(np.diff(stamps) > 0)  # newest first, never an old pair after a newer one
    dropped = np.array([m.dropped_frames for m in got])
    gaps = np.round(np.diff(stamps) / (1e9 / 30.0)).astype(int) - 1
    assert dropped[1:].sum() > 0 and np.all(dropped[1:] <= gaps)  # skipped pairs are counted
    pt = np.array([m.processing_time for m in got])
    # latency stays at one generation, whatever the machine's speed: the last five are typically no slower than
    # the first five. A queue would make each one wait longer than the one before by (generation time - frame
    # period), here about 0.3 s, so ~2 s between the two groups; one slow generation on a loaded machine is one
    # value, not a trend (seen in a fresh-clone run under load): medians, not the max
    assert np.median(pt[-5:]) < 2.0 * np.median(pt[:5]) + 0.1, pt
    assert [m.generation for m in got] == list(range(got[0].generation, got[0].generation + len(got)))
