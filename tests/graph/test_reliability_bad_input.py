"""Bad input on every input topic of every node (issue #9, part 1).

Each test starts one node once and fires a table of malformed messages at every topic it subscribes to,
each case several times in a burst. Then it checks that the node is alive, that its log has a clear line
for every kind of bad input and that the lines are throttled (``BadInput``: at most one per kind per
period), and that nothing was acted upon: vs-sim's arm holds still (it never received a valid command),
vs-servo answers every bad estimate / estimate without a usable joint state with q̇_d = 0 (never a
non-finite or non-zero command), vs-recognition publishes no estimate for any bad pair, vs-mobile-target
publishes no pose for a bad /clock. Finally a valid message shows that the node still serves.

The tables (``*_CASES``) are what docs/RELIABILITY.md counts; ``-s`` prints the messages sent and the log
lines per kind.
"""

from __future__ import annotations

import math
import re
import time
from collections import Counter

import numpy as np
import pytest
from geometry_msgs.msg import PoseStamped
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import CameraInfo, Image, JointState

from vs_interfaces.contract import (
    FRAME_CAMERA,
    FRAME_CAMERA_LEFT,
    FRAME_CAMERA_RIGHT,
    FRAME_WORLD,
    JOINT_NAMES,
    TOPICS,
    qos,
)
from vs_interfaces.conversions import ndarray_to_image, ns_to_stamp, stamp_to_ns
from vs_interfaces.msg import PoseEstimate, ServoStatus
from vs_interfaces.paper import E1_GOAL_C_PSI_M
from vs_testing.node_inputs import (
    STARTUP,
    RecognitionInputs,
    assert_counted,
    clock,
    estimate,
    goal,
    joint_state,
    render_e1_start,
    stamped_pose,
)

pytestmark = pytest.mark.graph

S = 1_000_000_000
F = 33_333_333
BURST = 3  # each case is sent this many times in a row
THROTTLE_PERIOD = 2.0  # BadInput's default period in every node
E1_GOAL = list(E1_GOAL_C_PSI_M)
E1_START_SHIFTED = [E1_GOAL[0] + 0.05, *E1_GOAL[1:]]  # a different goal: it would change the position error
NAN, INF = float("nan"), float("inf")
SEVEN = list(JOINT_NAMES)

# --------------------------------------------------------------------------------------------------------
# joint-state cases, shared by every JointState input: (case, kind in the log, message fields)
# --------------------------------------------------------------------------------------------------------
JOINT_STATE_CASES = [
    ("position_nan", dict(position=[NAN] + [0.0] * 6)),
    ("position_+inf", dict(position=[INF] * 7)),
    ("velocity_-inf", dict(velocity=[-INF] + [0.0] * 6)),
    ("position_6_values", dict(position=[0.0] * 6)),
    ("position_8_values", dict(position=[0.0] * 8)),
    ("empty_arrays", dict(name=[], position=[], velocity=[])),
    ("names_missing", dict(name=[])),
    ("names_wrong", dict(name=["j1", "j2", "j3", "j4", "j5", "j6", "j7"])),
    ("names_duplicate", dict(name=SEVEN[:6] + ["S1"])),
    ("names_6_of_7", dict(name=SEVEN[:6], position=[0.0] * 6, velocity=[0.0] * 6)),
    ("position_absurd_1e6_rad", dict(position=[1e6] * 7)),
    ("velocity_absurd_1e9", dict(velocity=[1e9] * 7)),
]


def tagged_lines(text: str) -> Counter:
    """Log lines per ``[kind]`` tag of BadInput."""
    return Counter(re.findall(r"\]: \[([\w:]+)\] ", text))


def check_throttled(text: str, kinds: set[str], elapsed: float) -> Counter:
    lines = tagged_lines(text)
    missing = sorted(k for k in kinds if lines[k] == 0)
    assert not missing, f"no log line for kinds {missing}; tagged lines: {dict(lines)}"
    limit = 1 + math.ceil(elapsed / THROTTLE_PERIOD)
    loud = {k: n for k, n in lines.items() if n > limit}
    assert not loud, f"not throttled (more than {limit} lines in {elapsed:.1f} s): {loud}"
    return lines


# --------------------------------------------------------------------------------------------------------
# /clock cases, shared by every node that runs on sim time: (case, Clock fields; "ahead" seconds are added to
# the last valid clock). Every one is rejected as ``clock`` (vs_interfaces.plausibility.ClockGuard, and
# vs_mobile_target's own checks); rclpy's time source additionally raises on the negative ones (counted as
# callback failures: the tests expect them).
# --------------------------------------------------------------------------------------------------------
CLOCK_CASES = [
    ("sec_negative", dict(sec=-1)),
    ("sec_int32_min", dict(sec=-(2**31))),
    ("sec_negative_nanosec_max", dict(sec=-1, nanosec=999_999_999)),
    ("nanosec_not_normalised", dict(ahead=0, nanosec=4_000_000_000)),
    ("nanosec_exactly_1e9", dict(ahead=0, nanosec=1_000_000_000)),
    ("nanosec_uint32_max", dict(ahead=0, nanosec=2**32 - 1)),
    ("far_future_int32_max", dict(sec=2**31 - 1)),
    ("jump_just_over_300_s", dict(ahead=301)),
    ("jump_ahead_1000_s", dict(ahead=1000)),
    ("jump_ahead_1e6_s", dict(ahead=1_000_000)),  # last: a node that took the bad clocks would now be here
]
CLOCK_NEGATIVE = {"sec_negative", "sec_int32_min", "sec_negative_nanosec_max"}
#: the callback failures a node reports for the bad clocks: rclpy's time source raises on each negative one
NEGATIVE_CLOCK_FAILURES = {"ValueError": len(CLOCK_NEGATIVE) * BURST}


def bad_clock(last_valid_ns: int, sec: int | None = None, ahead: int | None = None, nanosec: int = 0) -> Clock:
    return clock(last_valid_ns // S + ahead if ahead is not None else sec, nanosec)


def send_bad_clocks(g, pub_clock, last_valid_ns: int, sent: Counter) -> None:
    for _case, kw in CLOCK_CASES:
        for _ in range(BURST):
            pub_clock.publish(bad_clock(last_valid_ns, **kw))
            sent["clock"] += 1
            g.spin_for(0.03)


# --------------------------------------------------------------------------------------------------------
# vs-servo
# --------------------------------------------------------------------------------------------------------
#: (case, kind expected in the log or None if it is answered without a log line, estimate kwargs)
ESTIMATE_CASES = [
    ("position_nan", "estimate", dict(pos=(NAN, 0.0, 1.0))),
    ("position_+inf", "estimate", dict(pos=(0.0, INF, 1.0))),
    ("orientation_-inf", "estimate", dict(quat=(-INF, 0.0, 0.0, 1.0))),
    ("quaternion_zero", "estimate", dict(quat=(0.0, 0.0, 0.0, 0.0))),
    ("quaternion_not_unit", "estimate", dict(quat=(0.0, 0.0, 0.0, 2.0))),
    ("frame_id_unknown", "estimate", dict(frame_id="bogus_frame")),
    ("frame_id_world", "estimate", dict(frame_id=FRAME_WORLD)),
    ("fitness_nan", "estimate", dict(fitness=NAN)),
    ("fitness_inf", "estimate", dict(fitness=INF)),
    ("position_absurd_1e6_m", "estimate", dict(pos=(1e6, 1e6, 1e6))),
    ("marker_behind_camera", "estimate", dict(pos=(0.0, 0.0, -1.0))),
    ("stamp_far_future", "no_joint_state", dict(sec=2_000_000_000)),
    ("stamp_far_past", "no_joint_state", dict(sec=0)),
]

GOAL_CASES = [
    ("position_nan", dict(pos=(NAN, 0.0, 0.9))),
    ("position_inf", dict(pos=(0.0, 0.0, INF))),
    ("quaternion_zero", dict(quat=(0.0, 0.0, 0.0, 0.0))),
    ("quaternion_not_unit", dict(quat=(0.5, 0.5, 0.5, 0.5 + 1e-2))),
    ("quaternion_nan", dict(quat=(NAN, 0.0, 0.0, 1.0))),
    ("frame_id_unknown", dict(frame_id="bogus_frame")),
    ("position_absurd_1e6_m", dict(pos=(1e6, 0.0, 0.9))),
    ("goal_behind_camera", dict(pos=(0.0, 0.0, -0.9))),
    ("stamp_negative", dict(sec=-100)),
    ("quaternion_inf", dict(quat=(0.0, INF, 0.0, 1.0))),
    ("frame_id_world", dict(frame_id=FRAME_WORLD)),
    ("stamp_far_future", dict(sec=2_000_000_000)),
    ("nanosec_not_normalised", dict(nanosec=3_000_000_000)),
]


def _estimate(ns, **kw) -> PoseEstimate:
    return estimate(ns, **kw)


def _goal(ns, **kw) -> PoseStamped:
    return goal(ns, E1_GOAL, **kw)


def test_servo_holds_on_every_kind_of_bad_input(ros_graph):
    g = ros_graph
    cmds: dict[int, JointState] = {}
    status: dict[int, ServoStatus] = {}
    all_cmds: list[JointState] = []
    g.node.create_subscription(
        JointState,
        TOPICS.joint_command,
        lambda m: (cmds.__setitem__(stamp_to_ns(m.header.stamp), m), all_cmds.append(m)),
        qos("command"),
    )
    g.node.create_subscription(
        ServoStatus, TOPICS.servo_status, lambda m: status.__setitem__(stamp_to_ns(m.header.stamp), m), qos("state")
    )
    pub_clock = g.publisher(TOPICS.clock, Clock, "clock")
    pub_fjs = g.publisher(TOPICS.frame_joint_states, JointState, "sensor")
    pub_js = g.publisher(TOPICS.joint_states, JointState, "state")
    pub_est = g.publisher(TOPICS.pose_estimate, PoseEstimate, "state")
    pub_goal = g.publisher(TOPICS.servo_goal, PoseStamped, "state")
    servo = g.start_node("vs-servo", params={"goal_mode": "topic", "joint_state_wait": 0.2}, name="servo")
    # rclpy's own time source raises on the negative /clocks, and nothing else may raise
    g.expect_callback_failures("vs_servo", kinds=NEGATIVE_CLOCK_FAILURES)
    pubs = (pub_clock, pub_fjs, pub_js, pub_est, pub_goal)
    g.spin_until(
        lambda: all(p.get_subscription_count() > 0 for p in pubs) and g.node.count_publishers(TOPICS.joint_command) > 0,
        STARTUP,
        what="vs-servo's topics",
    )
    g.spin_for(0.5)

    def answer(ns):
        g.spin_until(lambda: ns in cmds and ns in status, 30, what=f"the answer to the estimate stamped {ns}")
        return np.array(cmds[ns].velocity), status[ns]

    def frame(t, *, fjs=True):
        pub_clock.publish(Clock(clock=ns_to_stamp(t)))
        if fjs:
            pub_fjs.publish(joint_state(t))
        g.spin_for(0.05)

    t0 = time.monotonic()
    t = 10 * S
    # a valid goal and a valid cycle first: the reference answer (non-zero)
    pub_goal.publish(_goal(t))
    g.spin_for(0.3)
    frame(t)
    pub_est.publish(_estimate(t))
    ref_qd, ref_st = answer(t)
    assert np.linalg.norm(ref_qd) > 0.05 and ref_st.state in (0, 2), ref_st.message

    sent = Counter()
    # 1. bad estimates (each with a valid frame joint state): every one answered with q̇_d = 0
    for case, kind, kw in ESTIMATE_CASES:
        for _ in range(BURST):
            t += F
            frame(t)
            m = _estimate(t, **kw)
            pub_est.publish(m)
            ns = stamp_to_ns(m.header.stamp)
            qd, st = answer(ns)
            assert np.all(np.isfinite(qd)) and not qd.any(), f"{case}: answered {qd.tolist()} ({st.message})"
            # a bad estimate stops the arm (STOPPED); one stamped where no joint state is leaves it WAITING
            want = ServoStatus.STOPPED if kind == "estimate" else ServoStatus.WAITING
            assert st.state == want, f"{case}: state {st.state} ({st.message}), expected {want}"
            sent[kind] += 1
    # 2. bad frame joint states and bad /joint_states: the estimate has no usable joint state -> q̇_d = 0
    for topic, pub, kind in (
        (TOPICS.frame_joint_states, pub_fjs, "frame_joint_state"),
        (TOPICS.joint_states, pub_js, "joint_state"),
    ):
        for case, over in JOINT_STATE_CASES:
            for _ in range(BURST):
                t += F
                frame(t, fjs=False)
                pub.publish(joint_state(t, **over))
                g.spin_for(0.02)
                pub_est.publish(_estimate(t))
                qd, st = answer(t)
                assert np.all(np.isfinite(qd)) and not qd.any(), f"{topic} {case}: answered {qd.tolist()}"
                assert st.state == ServoStatus.WAITING, f"{topic} {case}: state {st.state} ({st.message})"
                sent[kind] += 1
    # 3. bad /clocks: ignored by the servo's trusted clock; a goal stamped 1000 s after the last valid clock is
    # still "from the future" afterwards (it would not be, had the servo taken the 1e6 s jump), and is dropped
    send_bad_clocks(g, pub_clock, t, sent)
    pub_goal.publish(goal(t + 1000 * S, E1_START_SHIFTED))
    sent["goal"] += 1
    # 4. bad goals: dropped; the valid goal stays (same position error as the reference cycle)
    for case, kw in GOAL_CASES:
        for _ in range(BURST):
            pub_goal.publish(_goal(t, **kw))
            sent["goal"] += 1
    g.spin_for(0.5)
    t += F
    frame(t)
    pub_est.publish(_estimate(t))
    qd, st = answer(t)
    assert np.allclose(
        [st.position_error.x, st.position_error.y, st.position_error.z],
        [ref_st.position_error.x, ref_st.position_error.y, ref_st.position_error.z],
        atol=1e-9,
    ), "a bad goal replaced the valid one"
    assert np.linalg.norm(qd) > 0.0 and np.all(np.isfinite(qd))
    # no command ever non-finite or above the joint velocity limits
    from vs_interfaces.kinematics import ArmKinematics

    vmax = ArmKinematics().velocity_limits
    for c in all_cmds:
        v = np.array(c.velocity)
        assert np.all(np.isfinite(v)) and np.all(np.abs(v) <= vmax + 1e-9)
    g.spin_for(0.5)
    assert servo.alive()
    lines = check_throttled(servo.log_path.read_text(), set(sent), time.monotonic() - t0)
    counted = assert_counted(g, "vs_servo", sent)
    print("vs-servo bad inputs sent per kind:", dict(sent), "log lines:", dict(lines), "counted:", counted)


# --------------------------------------------------------------------------------------------------------
# vs-sim (realtime: commands act on arrival; the marker from the topic)
# --------------------------------------------------------------------------------------------------------
#: (case, kind in the log, command fields; "stamp" offsets are relative to the current sim time)
COMMAND_CASES = [
    ("velocity_nan", "non_finite", dict(name=SEVEN, velocity=[0.3, NAN, 0, 0, 0, 0, 0])),
    ("velocity_+inf", "non_finite", dict(name=SEVEN, velocity=[INF] * 7)),
    ("velocity_-inf", "non_finite", dict(name=[], velocity=[0, 0, 0, 0, 0, 0, -INF])),
    ("velocity_6_values", "wrong_length", dict(name=SEVEN, velocity=[0.3] * 6)),
    ("velocity_8_values_unnamed", "wrong_length", dict(name=[], velocity=[0.3] * 8)),
    ("empty_arrays", "wrong_length", dict(name=[], velocity=[])),
    ("names_wrong", "bad_names", dict(name=[f"j{i}" for i in range(7)], velocity=[0.3] * 7)),
    ("names_duplicate", "bad_names", dict(name=SEVEN[:6] + ["S1"], velocity=[0.3] * 7)),
    ("velocity_absurd_1e9", "absurd", dict(name=SEVEN, velocity=[1e9] * 7)),
    ("velocity_absurd_-1e3", "absurd", dict(name=SEVEN, velocity=[0, 0, 0, -1e3, 0, 0, 0])),
    ("stamp_far_past", "stale", dict(name=SEVEN, velocity=[0.3] * 7, stamp=-3 * S)),
    ("stamp_far_future", "stale", dict(name=SEVEN, velocity=[0.3] * 7, stamp=1_000_000 * S)),
    ("stamp_negative", "stale", dict(name=SEVEN, velocity=[0.3] * 7, sec=-5)),
]

#: (case, marker pose overrides)
MARKER_CASES = [
    ("position_nan", dict(pos=(NAN, 0.0, 0.5))),
    ("position_+inf", dict(pos=(INF, 0.0, 0.5))),
    ("position_-inf", dict(pos=(1.0, -INF, 0.5))),
    ("quaternion_zero", dict(quat=(0.0, 0.0, 0.0, 0.0))),
    ("quaternion_not_unit", dict(quat=(0.0, 0.0, 0.0, 3.0))),
    ("quaternion_nan", dict(quat=(0.0, NAN, 0.0, 1.0))),
    ("frame_id_unknown", dict(frame_id="bogus_frame")),
    ("frame_id_camera", dict(frame_id=FRAME_CAMERA)),
    ("position_absurd_1e6_m", dict(pos=(1e6, 0.0, 0.5))),
    ("stamp_negative", dict(sec=-7)),
]


def _marker(ns, frame_id=FRAME_WORLD, **kw) -> PoseStamped:
    return stamped_pose(PoseStamped(), ns, [1.3, 0.0, 0.5, 0.0, 0.0, 0.0], frame_id, **kw)


def test_sim_arm_holds_on_every_kind_of_bad_input(ros_graph):
    g = ros_graph
    states: list[JointState] = []
    gt_m: list[PoseStamped] = []
    sim_now = [0]
    g.node.create_subscription(JointState, TOPICS.joint_states, states.append, qos("state"))
    g.node.create_subscription(PoseStamped, TOPICS.gt_w_T_m, gt_m.append, qos("state"))
    g.node.create_subscription(
        Clock, TOPICS.clock, lambda m: sim_now.__setitem__(0, stamp_to_ns(m.clock)), qos("clock")
    )
    pub_cmd = g.publisher(TOPICS.joint_command, JointState, "command")
    pub_marker = g.publisher(TOPICS.mobile_w_T_m, PoseStamped, "state")
    sim = g.start_node("vs-sim", params={"clock_mode": "realtime", "marker_source": "topic"}, name="sim")
    g.spin_until(
        lambda: sim_now[0] > 1 * S and pub_cmd.get_subscription_count() > 0 and pub_marker.get_subscription_count() > 0,
        STARTUP,
        what="vs-sim running with its subscriptions",
    )
    g.spin_until(lambda: sim_now[0] > 4 * S, STARTUP, what="4 s of sim time (the arm settled)")
    t0 = time.monotonic()
    n_before = len(states)
    sent = Counter()
    for case, kind, kw in COMMAND_CASES:
        for _ in range(BURST):
            m = JointState()
            m.header.stamp = ns_to_stamp(max(0, sim_now[0] + kw.get("stamp", 0)))
            if "sec" in kw:
                m.header.stamp.sec = kw["sec"]
            m.name, m.velocity = kw["name"], [float(v) for v in kw["velocity"]]
            pub_cmd.publish(m)
            sent[kind] += 1
            g.spin_for(0.03)
    for case, kw in MARKER_CASES:
        for _ in range(BURST):
            pub_marker.publish(_marker(sim_now[0], **kw))
            sent["marker_pose"] += 1
            g.spin_for(0.03)
    g.spin_for(1.5)
    # the arm held: never moved on any of them
    held = states[n_before - 10 :]
    qd = np.array([m.velocity for m in held])
    q = np.array([m.position for m in held])
    assert len(held) > 50
    assert np.abs(qd).max() < 0.01, f"the arm moved on bad commands: max |q̇| = {np.abs(qd).max():.4f} rad/s"
    assert np.abs(q - q[0]).max() < 2e-3
    # no marker was placed from a bad pose (ground truth shows only finite, valid poses, if any)
    assert not gt_m, f"a bad marker pose was rendered: {gt_m[-1]}"
    # still serving: a valid marker pose is placed, a valid command moves W2
    pub_marker.publish(_marker(sim_now[0]))
    g.spin_until(lambda: len(gt_m) > 0, 30, what="the valid marker pose rendered")
    assert gt_m[-1].pose.position.x == pytest.approx(1.3)
    # ... and a valid command still moves the arm: W2 at 0.3 rad/s for 0.5 s (commands act on arrival in
    # realtime; each is stamped now, so it is fresh), the other joints at 0
    w2 = SEVEN.index("W2")
    n_valid = len(states)
    q_w2_before = states[-1].position[w2]
    for _ in range(25):
        m = JointState()
        m.header.stamp = ns_to_stamp(sim_now[0])
        m.name, m.velocity = SEVEN, [0.3 if k == w2 else 0.0 for k in range(7)]
        pub_cmd.publish(m)
        g.spin_for(0.02)
    moved = states[n_valid:]
    peak_w2 = max(abs(m.velocity[w2]) for m in moved)
    others = max(abs(v) for m in moved for k, v in enumerate(m.velocity) if k != w2)
    assert peak_w2 > 0.1, f"a valid command after the bad ones did not move W2 (peak |q̇_W2| {peak_w2:.4f} rad/s)"
    assert abs(moved[-1].position[w2] - q_w2_before) > 0.01 and others < 0.05
    assert sim.alive()
    lines = check_throttled(sim.log_path.read_text(), set(sent), time.monotonic() - t0)
    counted = assert_counted(g, "vs_sim", sent)
    print("vs-sim bad inputs sent per kind:", dict(sent), "log lines:", dict(lines), "counted:", counted)


# --------------------------------------------------------------------------------------------------------
# vs-recognition
# --------------------------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def scene_images():
    return render_e1_start()


def _bad_image(img: Image, case: str) -> Image:
    m = Image(
        header=img.header,
        height=img.height,
        width=img.width,
        encoding=img.encoding,
        is_bigendian=img.is_bigendian,
        step=img.step,
        data=img.data,
    )
    if case == "encoding_mono8":
        m.encoding = "mono8"
    elif case == "encoding_16UC1":
        m.encoding = "16UC1"
    elif case == "encoding_empty":
        m.encoding = ""
    elif case == "width_disagrees_with_data":
        m.width += 1
    elif case == "height_disagrees_with_data":
        m.height -= 1
    elif case == "step_too_small":
        m.step = m.width * 3 - 3
    elif case == "step_disagrees_with_data":
        m.step += 3
    elif case == "data_empty":
        m.data = b""
    elif case == "size_zero":
        m.width, m.height, m.step, m.data = 0, 0, 0, b""
    elif case == "frame_id_unknown":
        m.header.frame_id = "bogus_frame"
    else:
        raise AssertionError(case)
    return m


IMAGE_CASES = [
    "encoding_mono8",
    "encoding_16UC1",
    "encoding_empty",
    "width_disagrees_with_data",
    "height_disagrees_with_data",
    "step_too_small",
    "step_disagrees_with_data",
    "data_empty",
    "size_zero",
    "frame_id_unknown",
]
#: whole-pair cases: (case, kind)
PAIR_CASES = [
    ("left_right_sizes_differ", "frame"),
    ("pair_smaller_than_camera_info", "frame"),
    ("stamp_far_future", "future_stamp"),
    ("stamp_older_than_last_pair", "out_of_order"),
    ("right_image_never_comes", "unpaired"),
    ("left_image_never_comes", "unpaired"),
    ("left_right_stamps_differ", "unpaired"),
    ("left_image_twice", "duplicate"),
    ("stamp_negative", "stamp"),
    ("nanosec_not_normalised", "stamp"),
    ("frame_ids_swapped", "frame_id"),
]
#: camera-info cases: (case, kind); an unusable pair of infos skips the pairs that need them (``camera_info``)
INFO_CASES = [
    ("p_inf", "camera_info"),
    ("p_nan", "camera_info"),
    ("focal_zero", "camera_info"),
    ("focal_negative", "camera_info"),
    ("size_zero", "camera_info"),
    ("left_right_sizes_differ", "camera_info"),
    ("distortion_model_unknown", "camera_info"),
    ("d_nan", "camera_info"),
    ("d_3_values", "camera_info"),
    ("left_right_distortion_differ", "camera_info"),
    ("frame_id_unknown", "frame_id"),  # dropped on arrival: the valid infos before it stay in use
    ("frame_ids_swapped", "frame_id"),
]


def _bad_infos(l: CameraInfo, r: CameraInfo, case: str):
    def p_with(m: CameraInfo, i: int, v: float) -> None:
        p = list(m.p)
        p[i] = v
        m.p = p

    if case == "p_inf":  # (a wrong length cannot go over the wire: p is float64[12])
        p_with(r, 3, INF)
    elif case == "p_nan":
        p_with(l, 2, NAN)
    elif case == "focal_zero":
        p_with(l, 0, 0.0)
    elif case == "focal_negative":
        p_with(l, 5, -500.0)
    elif case == "size_zero":
        l.width = l.height = 0
    elif case == "left_right_sizes_differ":
        r.width, r.height = 640, 480
    elif case == "distortion_model_unknown":
        l.distortion_model = r.distortion_model = "fisheye_unknown"
    elif case == "d_nan":
        l.d = r.d = [NAN, 0.0, 0.0, 0.0, 0.0]
    elif case == "d_3_values":
        l.d = r.d = [-0.05, 0.0, 0.0]
    elif case == "left_right_distortion_differ":
        r.d = [-0.05, 0.0, 0.0, 0.0, 0.0]
    elif case == "frame_id_unknown":
        l.header.frame_id = "bogus_frame"
    elif case == "frame_ids_swapped":
        l.header.frame_id, r.header.frame_id = FRAME_CAMERA_RIGHT, FRAME_CAMERA_LEFT
    else:
        raise AssertionError(case)
    return l, r


def test_recognition_publishes_nothing_on_every_kind_of_bad_input(ros_graph, scene_images):
    g = ros_graph
    rig, (left, right) = scene_images
    inp = RecognitionInputs(g, rig, left, right)
    estimates: dict[int, PoseEstimate] = {}
    sub = g.node.create_subscription(
        PoseEstimate, TOPICS.pose_estimate, lambda m: estimates.setdefault(stamp_to_ns(m.header.stamp), m), qos("state")
    )
    rec = g.start_node("vs-recognition", name="rec")
    # rclpy's own time source raises on the negative /clocks, and nothing else may raise
    g.expect_callback_failures("vs_recognition", kinds=NEGATIVE_CLOCK_FAILURES)
    inp.wait_subscribed(lambda: sub.get_publisher_count() > 0 and inp.pub_clock.get_subscription_count() > 0)
    imgs, frame = inp.images, inp.frame

    def served(t):
        g.spin_until(lambda: t in estimates, 30, what=f"the estimate stamped {t}")
        return estimates[t]

    def stamped(img: Image, sec: int, nanosec: int) -> Image:
        img.header.stamp.sec, img.header.stamp.nanosec = sec, nanosec
        return img

    t0 = time.monotonic()
    t = 100 * F
    inp.infos(t)
    frame(t)
    gen0 = served(t).generation
    bad_stamps: list[int] = []
    sent = Counter()
    # 1. one bad image per pair (left or right), each kind
    for case in IMAGE_CASES:
        for k in range(BURST):
            t += F
            li, ri = imgs(t)
            if k % 2:
                frame(t, r_img=_bad_image(ri, case))
            else:
                frame(t, l_img=_bad_image(li, case))
            bad_stamps.append(t)
            sent["frame_id" if case == "frame_id_unknown" else "frame"] += 1
    # 2. whole-pair cases
    for case, kind in PAIR_CASES:
        for _ in range(BURST):
            t += F
            li, ri = imgs(t)
            half = [
                ndarray_to_image(np.ascontiguousarray(a[::2, ::2]), ns_to_stamp(t), f)
                for a, f in ((left, FRAME_CAMERA_LEFT), (right, FRAME_CAMERA_RIGHT))
            ]
            if case == "left_right_sizes_differ":
                frame(t, r_img=half[1])
            elif case == "pair_smaller_than_camera_info":
                frame(t, l_img=half[0], r_img=half[1])
            elif case == "stamp_far_future":
                far = t + 1_000_000 * S
                fl, fr = imgs(far)
                frame(t, l_img=fl, r_img=fr)
                bad_stamps.append(far)
            elif case == "stamp_older_than_last_pair":
                ol, orr = imgs(50 * F)
                frame(t, l_img=ol, r_img=orr)
                bad_stamps.append(50 * F)
            elif case in ("right_image_never_comes", "left_image_never_comes"):
                inp.pub_clock.publish(clock(t // S, t % S))
                inp.pubs["left" if case.startswith("right") else "right"].publish(
                    li if case.startswith("right") else ri
                )
                g.spin_for(0.05)
            elif case == "left_right_stamps_differ":  # the right image half a frame later: no partner either
                frame(t, r_img=imgs(t + F // 2)[1])
                bad_stamps.append(t + F // 2)
            elif case == "left_image_twice":  # the second left image of a stamp is dropped; the pair is served
                inp.pubs["left"].publish(imgs(t)[0])
                frame(t)
                served(t)
                sent[kind] += 1
                continue
            elif case == "stamp_negative":
                frame(t, l_img=stamped(li, -1, 0), r_img=stamped(ri, -1, 0))
            elif case == "nanosec_not_normalised":
                sec = t // S
                frame(t, l_img=stamped(li, sec, 2_000_000_000), r_img=stamped(ri, sec, 2_000_000_000))
                bad_stamps.append(sec * S + 2_000_000_000)
            elif case == "frame_ids_swapped":
                li.header.frame_id, ri.header.frame_id = FRAME_CAMERA_RIGHT, FRAME_CAMERA_LEFT
                frame(t, l_img=li, r_img=ri)
            bad_stamps.append(t)
            sent[kind] += 1
        if kind == "unpaired":
            t += F
            frame(t)  # the pair that makes the lone images unpairable
            served(t)
    # 3. bad camera infos: the next pair is skipped; valid infos again afterwards
    for case, kind in INFO_CASES:
        for _ in range(BURST):
            t += F
            inp.infos(t, lambda l_, r_: _bad_infos(l_, r_, case))
            g.spin_for(0.05)
            frame(t)
            if kind != "frame_id":  # stored; the pair that needs them is skipped (frame_id: dropped on arrival)
                bad_stamps.append(t)
            sent[kind] += 1
        inp.infos(t)
    g.spin_for(0.3)
    # 4. bad frame joint states: rejected; the pair is still served (MFF skipped for it or the next)
    js_stamps = []
    for case, over in JOINT_STATE_CASES:
        if case == "velocity_absurd_1e9" or case == "position_absurd_1e6_rad":
            continue  # see below: the recogniser takes q, q̇ as measured (checked separately)
        for _ in range(BURST):
            t += F
            frame(t, js=joint_state(t, **over))
            js_stamps.append(t)
            sent["joint_state"] += 1
    for ts in js_stamps:
        served(ts)
    # 5. bad /clocks: ignored by the trusted clock; a pair stamped 1000 s after the last valid clock is still
    # "from the future" afterwards (it would not be, had the node taken the 1e6 s jump) and gets no estimate
    send_bad_clocks(g, inp.pub_clock, t, sent)
    fut = t + 1000 * S
    fl, fr = imgs(fut)
    inp.pubs["left"].publish(fl)
    inp.pubs["right"].publish(fr)
    bad_stamps.append(fut)
    sent["future_stamp"] += 1
    # 6. still serving, the population kept: the bad pairs consumed no generation
    t += F
    inp.infos(t)
    g.spin_for(0.2)
    frame(t)
    last = served(t)
    g.spin_for(1.0)
    leaked = sorted(set(bad_stamps) & set(estimates))
    assert not leaked, f"estimates were published for bad pairs stamped {leaked}"
    assert last.generation == gen0 + len(estimates) - 1, "a bad pair consumed a generation"
    assert all(np.isfinite([e.pose.position.x, e.pose.position.y, e.pose.position.z]).all() for e in estimates.values())
    assert rec.alive()
    kinds = set(sent) | {"mff_skipped"}
    lines = check_throttled(rec.log_path.read_text(), kinds, time.monotonic() - t0)
    counted = assert_counted(g, "vs_recognition", sent)
    print(
        "vs-recognition bad inputs sent per kind:",
        dict(sent),
        "log lines:",
        dict(lines),
        "counted:",
        counted,
        "estimates:",
        len(estimates),
    )


# --------------------------------------------------------------------------------------------------------
# vs-mobile-target: its only input is /clock
# --------------------------------------------------------------------------------------------------------
def test_mobile_target_drops_bad_clocks(ros_graph):
    g = ros_graph
    poses: list[PoseStamped] = []
    sub = g.node.create_subscription(PoseStamped, TOPICS.mobile_w_T_m, poses.append, qos("state"))
    pub_clock = g.publisher(TOPICS.clock, Clock, "clock")
    node = g.start_node("vs-mobile-target", name="mobile")
    # rclpy's own time source raises on the negative /clocks, and nothing else may raise
    g.expect_callback_failures("vs_mobile_target", kinds=NEGATIVE_CLOCK_FAILURES)
    g.spin_until(
        lambda: pub_clock.get_subscription_count() > 0 and sub.get_publisher_count() > 0,
        STARTUP,
        what="vs-mobile-target's topics",
    )
    g.spin_for(0.5)
    t0 = time.monotonic()
    pub_clock.publish(Clock(clock=ns_to_stamp(S)))
    g.spin_until(lambda: len(poses) >= 1, 30, what="the pose for t = 1 s")
    sent = Counter()
    send_bad_clocks(g, pub_clock, S, sent)
    g.spin_for(1.0)
    stamps = [stamp_to_ns(p.header.stamp) for p in poses]
    assert stamps == [S], f"poses published for bad clocks: {stamps}"
    pub_clock.publish(Clock(clock=ns_to_stamp(S + F)))
    g.spin_until(lambda: len(poses) >= 2, 30, what="the pose for the next valid clock")
    assert stamp_to_ns(poses[-1].header.stamp) == S + F
    assert node.alive()
    text = node.log_path.read_text()
    lines = tagged_lines(text)
    assert lines["clock"] >= 1 and any(k.startswith("callback:") for k in lines), dict(lines)
    assert all(n <= 1 + math.ceil((time.monotonic() - t0) / 2.0) for n in lines.values()), dict(lines)
    # every bad clock counted: the negative ones also by the node itself (not only by rclpy's time source)
    counted = assert_counted(g, "vs_mobile_target", sent)
    print("vs-mobile-target bad clocks sent per kind:", dict(sent), "log lines:", dict(lines), "counted:", counted)
