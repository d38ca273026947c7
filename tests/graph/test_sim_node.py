"""vs-sim as a real process over DDS: streams alone in realtime; lockstep with an instant responder
(one joint at a commanded speed, NaN / wrong-length answers, missing answers, bit-identical reruns);
a stale command in realtime; the marker placed from a topic stamp by stamp; refusing bad parameters."""

from __future__ import annotations

import itertools

import numpy as np
import pinocchio as pin
import pytest
from geometry_msgs.msg import PoseStamped
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import CameraInfo, Image, JointState

from vs_interfaces.contract import FRAME_CAMERA, FRAME_CAMERA_LEFT, FRAME_CAMERA_RIGHT, FRAME_WORLD, TOPICS, W_T_E0, qos
from vs_interfaces.conversions import (
    camera_infos_to_rig,
    image_to_ndarray,
    ns_to_stamp,
    pose_to_se3,
    se3_to_pose_stamped,
    stamp_to_ns,
)
from vs_interfaces.kinematics import Q_E0
from vs_interfaces.paper import E1_START_C_PSI_M
from vs_interfaces.se3 import se3_to_psi
from vs_sim.responder import InstantResponder

pytestmark = pytest.mark.graph

S = 1_000_000_000
FRAME_NS = S / 30.0
E1_START = list(E1_START_C_PSI_M)
STARTUP = 90.0  # s: generous, the machine is shared
REFUSED = itertools.count()  # node names of the refused starts (one graph for all: each its own log)


def frames_until(g, responder, n_frames, timeout=120.0):
    g.spin_until(
        lambda: len(responder.frames) >= n_frames,
        timeout,
        what=f"{n_frames} frames from vs-sim (got {len(responder.frames)})",
    )
    return responder.trajectory()


@pytest.fixture(scope="class")
def realtime_sim(shared_ros_graph):
    """vs-sim alone in realtime (default parameters), streaming: one process for the tests that only read it."""
    shared_ros_graph.start_node("vs-sim", params={"clock_mode": "realtime"}, name="sim")
    shared_ros_graph.wait_for(TOPICS.left_image, Image, timeout=STARTUP, qos="sensor")
    return shared_ros_graph


class TestRealtimeAlone:
    def test_streams_states_images_and_clock(self, realtime_sim):
        """Acceptance: vs-sim runs alone in realtime; a plain subscriber sees 7-joint states at the default
        joint_state_rate (the frame rate) and both image streams at 30 fps (checked on the sim-time stamps: every
        sample and frame present, none lost)."""
        ros_graph = realtime_sim
        got = {k: [] for k in ("js", "left", "right", "info_l", "info_r", "clock", "gt")}
        n = ros_graph.node
        subs = [
            n.create_subscription(JointState, TOPICS.joint_states, got["js"].append, qos("state")),
            n.create_subscription(Image, TOPICS.left_image, got["left"].append, qos("sensor")),
            n.create_subscription(Image, TOPICS.right_image, got["right"].append, qos("sensor")),
            n.create_subscription(CameraInfo, TOPICS.left_info, got["info_l"].append, qos("sensor")),
            n.create_subscription(CameraInfo, TOPICS.right_info, got["info_r"].append, qos("sensor")),
            n.create_subscription(Clock, TOPICS.clock, got["clock"].append, qos("clock")),
            n.create_subscription(PoseStamped, TOPICS.gt_c_T_m, got["gt"].append, qos("state")),
        ]
        ros_graph.spin_until(
            lambda: len(got["left"]) >= 60 and len(got["right"]) >= 60, 120, what="two seconds of stereo frames"
        )
        for s in subs:
            n.destroy_subscription(s)
        js = got["js"]
        assert all(len(m.name) == len(m.position) == len(m.velocity) == len(m.effort) == 7 for m in js)
        for key, period in (("js", FRAME_NS), ("left", FRAME_NS), ("right", FRAME_NS)):
            stamps = np.array([stamp_to_ns(m.header.stamp) for m in got[key]])
            steps = np.diff(stamps) / period
            # on the sim-time grid, in order; a (rare) gap would be the test process's own queue overflowing
            assert np.all(np.abs(steps - np.round(steps)) < 1e-6) and np.all(np.round(steps) >= 1), key
            assert np.mean(np.round(steps) == 1) > 0.95, key
        rights = {stamp_to_ns(m.header.stamp): m for m in got["right"]}
        left = next(m for m in reversed(got["left"]) if stamp_to_ns(m.header.stamp) in rights)
        right = rights[stamp_to_ns(left.header.stamp)]  # a stereo pair: same stamp on both streams
        assert (left.width, left.height, left.encoding) == (320, 240, "rgb8")
        assert left.header.frame_id == FRAME_CAMERA_LEFT and right.header.frame_id == FRAME_CAMERA_RIGHT
        assert left.header.stamp == right.header.stamp
        img = image_to_ndarray(left)
        red = (img[:, :, 0] > 150) & (img[:, :, 1] < 80) & (img[:, :, 2] < 80)
        assert red.sum() > 50  # the red ball is in view
        rig = camera_infos_to_rig(got["info_l"][-1], got["info_r"][-1])
        assert rig.baseline == pytest.approx(0.15) and rig.camera.fx == pytest.approx(160 / np.tan(np.radians(19)))
        clocks = [stamp_to_ns(m.clock) for m in got["clock"]]
        assert clocks == sorted(clocks) and clocks[-1] > clocks[0]
        np.testing.assert_allclose(se3_to_psi(pose_to_se3(got["gt"][0].pose)), E1_START, atol=1e-4)
        assert got["gt"][0].header.frame_id == FRAME_CAMERA

    def test_counts_every_frame_due_as_published_or_slipped(self, realtime_sim):
        """Realtime vs-sim reports on /diagnostics what it could not do on time (issue #15): frames published more
        than a frame period late (late_frames) and frames' worth of sim time it dropped to stay on the wall clock
        (slipped_frames). Whatever the machine's speed, published + slipped frames follow the wall clock at 30 fps
        (within the pacer's 0.1 s catch-up window and the reports' timing), and late frames are published frames."""
        import time

        from diagnostic_msgs.msg import DiagnosticArray

        reports: list[tuple[float, dict[str, int]]] = []

        def on_diag(msg) -> None:
            for st in msg.status:
                if st.name == "vs_sim":
                    reports.append((time.monotonic(), {kv.key: int(kv.value) for kv in st.values}))

        ros_graph = realtime_sim
        sub = ros_graph.node.create_subscription(DiagnosticArray, TOPICS.diagnostics, on_diag, qos("state"))
        ros_graph.spin_until(lambda: reports and reports[-1][1].get("frames", 0) >= 30, STARTUP, what="frames reported")
        first = reports[-1]
        ros_graph.spin_until(lambda: reports[-1][0] - first[0] >= 6.0, 60, what="6 s of reports")
        last = reports[-1]
        ros_graph.node.destroy_subscription(sub)
        wall = last[0] - first[0]
        (a, b) = (first[1], last[1])
        due = (b["frames"] - a["frames"]) + (b["slipped_frames"] - a["slipped_frames"])
        assert abs(due - 30.0 * wall) <= 0.15 * 30.0 * wall + 6, (due, wall, a, b)
        assert 0 <= b["late_frames"] <= b["frames"] and b["slipped_frames"] >= 0
        assert a["missed_commands"] == b["missed_commands"] == 0  # realtime: nothing waits for answers


def test_constant_command_on_one_joint_moves_only_that_joint(ros_graph):
    """Lockstep + instant responder: q̇_d = 0.3 rad/s on E2. Tolerance: from 0.5 s on, E2 within 3 % of
    0.3 rad/s and every other joint below 0.005 rad/s; other joints stay within 0.01 rad of q_e0."""
    v = np.zeros(7)
    v[4] = 0.3
    r = InstantResponder(ros_graph.node, lambda k, t, q: v)
    ros_graph.start_node("vs-sim", name="sim")
    t, q, qd = frames_until(ros_graph, r, 46)
    assert np.allclose(np.diff(t), FRAME_NS, atol=1)  # every frame, in order
    np.testing.assert_allclose(q[0], Q_E0, atol=1e-6)
    late = t > 0.5 * S
    assert np.all(np.abs(qd[late, 4] - 0.3) < 0.009)
    assert np.abs(np.delete(qd[late], 4, axis=1)).max() < 0.005
    assert np.abs(np.delete(q - Q_E0, 4, axis=1)).max() < 0.01
    # E2 moved by 0.3 rad/s x (t - 30 ms latency), up to the velocity loop's lag
    assert q[-1, 4] - Q_E0[4] == pytest.approx(0.3 * (t[-1] / S - 0.030), abs=0.005)


def test_nan_and_wrong_length_commands_and_missing_answers(ros_graph):
    """Frames 0-19: 0.4 rad/s on W2; 20-29: NaN (replaced by q̇_d = 0: the arm stops); 30-32: only six
    velocities (rejected; no answer -> after lockstep_timeout q̇_d = 0, counted); 33-: no answer at all.
    The sim keeps going throughout and says so in its log."""

    def velocity(k, t, q):
        if k < 20:
            return [0, 0, 0, 0, 0, 0, 0.4]
        if k < 30:
            return [0, 0, 0, 0, 0, 0, float("nan")]
        return [0.1] * 6 if k < 33 else None

    r = InstantResponder(ros_graph.node, velocity, names=None)
    sim = ros_graph.start_node("vs-sim", params={"lockstep_timeout": 1.0}, name="sim")
    t, q, qd = frames_until(ros_graph, r, 38)
    k = np.round(t / FRAME_NS).astype(int)
    assert np.all(np.abs(qd[(k >= 10) & (k < 20), 6] - 0.4) < 0.02)  # moving
    assert np.abs(qd[k >= 25]).max() < 0.01  # stopped by the NaN answers, and held
    ros_graph.spin_for(0.5)
    log = sim.log_tail(200)
    assert "NaN/inf: replaced by q̇_d = 0" in log
    assert "wrong number of joint velocities" in log
    assert "within lockstep_timeout" in log
    assert sim.alive()


def test_stale_command_stops_the_arm_within_the_timeout(ros_graph):
    """Realtime: the responder answers frames for 1 s of sim time from the first frame it sees, then falls
    silent; the last command is replaced by q̇_d = 0 command_timeout (here 0.2 s, generous for a loaded
    machine) after its stamp, and the arm is at rest 0.15 s later."""
    v = np.zeros(7)
    v[0] = 0.2
    state = {"first": None, "last": None}

    def velocity(k, t, q):
        if state["first"] is None:
            state["first"] = t
        if t < state["first"] + 1.0 * S:
            state["last"] = t
            return v
        return None

    r = InstantResponder(ros_graph.node, velocity)
    ros_graph.start_node("vs-sim", params={"clock_mode": "realtime", "command_timeout": 0.2}, name="sim")
    ros_graph.spin_until(
        lambda: state["first"] is not None and max(r.frames) > state["first"] + 2.0 * S,
        120,
        what="2 s of realtime frames",
    )
    t, q, qd = r.trajectory()
    assert np.abs(qd[:, 0] - 0.2).min() < 0.01, "the commands never moved the arm (machine overloaded?)"
    t_last = state["last"]
    after = t > t_last + (0.2 + 0.15) * S
    assert after.sum() >= 5 and np.abs(qd[after, 0]).max() < 0.01


def run_lockstep_once(g, name, n_frames=60):
    rng = np.random.default_rng(11)
    cmds = rng.uniform(-0.15, 0.15, size=(n_frames + 10, 7))
    r = InstantResponder(g.node, lambda k, t, q: cmds[k])
    g.start_node("vs-sim", params={"lockstep_timeout": 60.0}, name=name)
    t, q, qd = frames_until(g, r, n_frames)
    r.close()
    g.close()
    return t[:n_frames], q[:n_frames], qd[:n_frames]


def test_lockstep_runs_are_bit_identical(ros_graph_factory):
    t1, q1, v1 = run_lockstep_once(ros_graph_factory(), "sim_a")
    t2, q2, v2 = run_lockstep_once(ros_graph_factory(), "sim_b")
    assert np.array_equal(t1, t2)
    assert np.array_equal(q1, q2) and np.array_equal(v1, v2)
    assert np.abs(q1[-1] - q1[0]).max() > 0.01  # it did move


def test_marker_from_topic_waits_for_each_frame_stamp(ros_graph):
    """marker_source:=topic in lockstep: a stand-in for vs-mobile-target answers every /clock with ʷT_M(t);
    each frame is rendered with the pose stamped exactly like it (ground truth shows it)."""
    pub = ros_graph.publisher(TOPICS.mobile_w_T_m, PoseStamped, "state")
    w_T_m0 = pin.SE3(W_T_E0[:3, :3].copy(), np.array([1.918, 0.0, 0.455]))  # 1 m in front of Σ_E0

    def w_T_m(ns):
        T = w_T_m0.copy()
        T.translation = T.translation + np.array([0.0, 0.05 * ns / S, 0.0])  # 5 cm/s to the left
        return T

    def on_clock(msg):
        ns = stamp_to_ns(msg.clock)
        pub.publish(se3_to_pose_stamped(w_T_m(ns), ns_to_stamp(ns), FRAME_WORLD))

    ros_graph.node.create_subscription(Clock, TOPICS.clock, on_clock, qos("clock"))
    gt = {}
    ros_graph.node.create_subscription(
        PoseStamped, TOPICS.gt_w_T_m, lambda m: gt.__setitem__(stamp_to_ns(m.header.stamp), m), qos("state")
    )
    r = InstantResponder(ros_graph.node, lambda k, t, q: np.zeros(7))
    ros_graph.start_node("vs-sim", params={"marker_source": "topic"}, name="sim")
    frames_until(ros_graph, r, 20)
    ros_graph.spin_for(0.3)
    stamps = sorted(gt)[:20]
    assert np.allclose(np.diff(stamps), FRAME_NS, atol=1)
    for ns in stamps:
        np.testing.assert_allclose(pose_to_se3(gt[ns].pose).translation, w_T_m(ns).translation, atol=1e-9)


@pytest.mark.parametrize(
    "params, message",
    [
        ({"physics_rate": 1000.0}, "must divide physics_rate"),
        ({"clock_mode": "fast"}, "clock_mode"),
        ({"q_start": [0.0, 3.0, 0.0, 0.0, 0.0, 0.0, 0.0]}, "outside the joint limits"),
        ({"w_T_m": [1.0, 0.0, 0.5, 0.0, 0.0, 0.0, 2.0]}, "not a unit quaternion"),
        ({"exposure_time": -0.01}, "exposure_time"),
        ({"distortion_model": "fisheye"}, "distortion_model"),
    ],
)
def test_invalid_parameters_refuse_to_start(shared_ros_graph, params, message):
    """Each node exits at once: the cases share one graph (each node its own name, so its own log)."""
    node = shared_ros_graph.run_to_exit("vs-sim", params, name=f"sim{next(REFUSED)}", timeout=STARTUP)
    assert node.returncode == 2
    log = node.log_tail(40)
    assert "refusing to start: parameter " in log and message in log, log  # the one format of every refusal


def test_lockstep_waits_for_late_starters(ros_graph):
    """Frame 0 is re-published until the first answer: a responder that joins 3 s after the sim started
    still gets frame 0 (stamp 0), and the run then proceeds frame by frame with nothing missed."""
    sim = ros_graph.start_node("vs-sim", params={"startup_republish_period": 0.5}, name="sim")
    ros_graph.wait_for(TOPICS.frame_joint_states, JointState, timeout=STARTUP, qos="sensor")
    ros_graph.spin_for(3.0)
    r = InstantResponder(ros_graph.node, lambda k, t, q: np.zeros(7))
    t, _, _ = frames_until(ros_graph, r, 10)
    assert t[0] == 0 and np.allclose(np.diff(t), FRAME_NS, atol=1)
    assert "[missed_command]" not in sim.log_tail(100)


def test_duration_stops_the_sim_cleanly(ros_graph):
    """duration:=0.5 -> 15 frames (0 ... 14/30 s), then exit code 0."""
    r = InstantResponder(ros_graph.node, lambda k, t, q: np.zeros(7))
    sim = ros_graph.start_node("vs-sim", params={"duration": 0.5}, name="sim")
    ros_graph.spin_until(lambda: not sim.alive(), 120, what="vs-sim to stop after 0.5 s of sim time", check_nodes=False)
    assert sim.returncode == 0, sim.log_tail()
    assert sorted(r.frames) == [round(k * FRAME_NS) for k in range(15)]  # frames 0..14, then t = 0.5 s: stop
    assert "duration 0.5 s reached" in sim.log_tail(20)


def test_realistic_cameras_publish_their_lens_distortion(ros_graph):
    """realistic:=true: both CameraInfo messages carry plumb_bob D = the realistic lens, and the rig read from
    them projects with it (the images are rendered through the same D: tests/unit/test_sim_camera_effects.py)."""
    from vs_sim.params import REALISTIC

    ros_graph.start_node("vs-sim", params={"clock_mode": "realtime", "realistic": True}, name="sim")
    left = ros_graph.wait_for(TOPICS.left_info, CameraInfo, timeout=STARTUP)
    right = ros_graph.wait_for(TOPICS.right_info, CameraInfo, timeout=STARTUP)
    for m in (left, right):
        assert m.distortion_model == "plumb_bob"
        np.testing.assert_allclose(m.d, REALISTIC["distortion_coeffs"])
    rig = camera_infos_to_rig(left, right)
    assert rig.camera.D == tuple(REALISTIC["distortion_coeffs"]) and rig.camera.distorted
