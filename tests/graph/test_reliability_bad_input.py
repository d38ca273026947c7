"""Bad input on every input topic of every node (issue #9, part 1).

Each class starts one node once (its own graph, shared by the class's tests: ``shared_ros_graph``) and fires
the cases of a table at every topic it subscribes to, each case its own test and sent several times in a burst.
Each case checks that nothing was acted upon: vs-sim's arm holds still and no marker is placed, vs-servo
answers every bad estimate / estimate without a usable joint state with q̇_d = 0 and keeps its valid goal,
vs-recognition publishes no estimate for the bad pair, vs-mobile-target publishes no pose for a bad /clock; a
bad /clock is not taken (what it would have let through is still refused) and the next valid message is served.
The last tests of each class check the whole barrage: the node is alive, its log has a clear line for every kind
of bad input and the lines are throttled (``BadInput``: at most one per kind per period), its /diagnostics counts
every rejection, and a valid message shows that the node still serves.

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
from vs_interfaces.plausibility import FUTURE_STAMP_TOLERANCE_NS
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
# the last valid clock). Every one is rejected as ``clock`` by the node's one /clock reader
# (vs_interfaces.ros_main.TrustedClock: plausibility.ClockGuard) before rclpy's time source or the node sees it: no
# callback raises (FailureLedger holds every node to none).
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
    ("jump_ahead_1e6_s", dict(ahead=1_000_000)),
]


def bad_clock(last_valid_ns: int, sec: int | None = None, ahead: int | None = None, nanosec: int = 0) -> Clock:
    return clock(last_valid_ns // S + ahead if ahead is not None else sec, nanosec)


def clock_ns(m: Clock) -> int:
    return m.clock.sec * S + m.clock.nanosec


def probe_stamp(bad: Clock, last_valid_ns: int) -> int | None:
    """Where a bad /clock would have put a node's clock, when that is far enough ahead of the last valid clock for a
    stamp there to be refused as from the future (FUTURE_STAMP_TOLERANCE_NS, with a second's margin); None if not."""
    t = clock_ns(bad)
    return t if t - last_valid_ns > FUTURE_STAMP_TOLERANCE_NS + S else None


class FailureLedger:
    """The callback failures a node's cases may provoke: none (a bad /clock no longer reaches rclpy's time source,
    which raised on a negative one), kept as the graph's exact expectation for the node: teardown fails on any."""

    def __init__(self, g, node: str):
        self.g, self.node, self.kinds = g, node, Counter()
        g.expect_callback_failures(node, kinds={})


def send_clock_case(g, pub_clock, last_valid_ns: int, case: str, kw: dict, sent: Counter) -> Clock:
    """One /clock case, BURST times; the bad clock sent."""
    m = bad_clock(last_valid_ns, **kw)
    for _ in range(BURST):
        pub_clock.publish(m)
        sent["clock"] += 1
        g.spin_for(0.03)
    return m


CLOCK_IDS = [c for c, _ in CLOCK_CASES]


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


class ServoRig:
    """vs-servo (goal_mode:=topic) in its own graph, with the test's publishers of its five inputs and what it
    answered; the reference answer of a valid goal, frame and estimate first."""

    def __init__(self, g):
        self.g = g
        self.cmds: dict[int, JointState] = {}
        self.status: dict[int, ServoStatus] = {}
        self.all_cmds: list[JointState] = []
        g.node.create_subscription(
            JointState,
            TOPICS.joint_command,
            lambda m: (self.cmds.__setitem__(stamp_to_ns(m.header.stamp), m), self.all_cmds.append(m)),
            qos("command"),
        )
        g.node.create_subscription(
            ServoStatus,
            TOPICS.servo_status,
            lambda m: self.status.__setitem__(stamp_to_ns(m.header.stamp), m),
            qos("state"),
        )
        self.pub_clock = g.publisher(TOPICS.clock, Clock, "clock")
        self.pub_fjs = g.publisher(TOPICS.frame_joint_states, JointState, "sensor")
        self.pub_js = g.publisher(TOPICS.joint_states, JointState, "state")
        self.pub_est = g.publisher(TOPICS.pose_estimate, PoseEstimate, "state")
        self.pub_goal = g.publisher(TOPICS.servo_goal, PoseStamped, "state")
        self.proc = g.start_node("vs-servo", params={"goal_mode": "topic", "joint_state_wait": 0.2}, name="servo")
        self.failures = FailureLedger(g, "vs_servo")  # nothing may raise
        pubs = (self.pub_clock, self.pub_fjs, self.pub_js, self.pub_est, self.pub_goal)
        g.spin_until(
            lambda: (
                all(p.get_subscription_count() > 0 for p in pubs) and g.node.count_publishers(TOPICS.joint_command) > 0
            ),
            STARTUP,
            what="vs-servo's topics",
        )
        g.spin_for(0.5)
        self.sent: Counter = Counter()
        self.t0 = time.monotonic()
        self.t = 10 * S
        # a valid goal and a valid cycle first: the reference answer (non-zero)
        self.pub_goal.publish(_goal(self.t))
        g.spin_for(0.3)
        self.frame(self.t)
        self.pub_est.publish(_estimate(self.t))
        self.ref_qd, self.ref_st = self.answer(self.t)

    def answer(self, ns):
        self.g.spin_until(
            lambda: ns in self.cmds and ns in self.status, 30, what=f"the answer to the estimate stamped {ns}"
        )
        return np.array(self.cmds[ns].velocity), self.status[ns]

    def frame(self, t, *, fjs=True):
        self.pub_clock.publish(Clock(clock=ns_to_stamp(t)))
        if fjs:
            self.pub_fjs.publish(joint_state(t))
        self.g.spin_for(0.05)

    def valid_cycle(self):
        """The next frame with a valid estimate: its answer (q̇_d, status)."""
        self.t += F
        self.frame(self.t)
        self.pub_est.publish(_estimate(self.t))
        return self.answer(self.t)

    def assert_valid_goal_kept(self, why: str) -> None:
        """A valid cycle is answered as the reference was: the same position error (the valid goal still holds)."""
        qd, st = self.valid_cycle()
        assert np.allclose(
            [st.position_error.x, st.position_error.y, st.position_error.z],
            [self.ref_st.position_error.x, self.ref_st.position_error.y, self.ref_st.position_error.z],
            atol=1e-9,
        ), why
        assert np.linalg.norm(qd) > 0.0 and np.all(np.isfinite(qd))


@pytest.fixture(scope="class")
def servo(shared_ros_graph):
    return ServoRig(shared_ros_graph)


JOINT_STATE_TOPICS = [
    (TOPICS.frame_joint_states, "pub_fjs", "frame_joint_state"),
    (TOPICS.joint_states, "pub_js", "joint_state"),
]


class TestServo:
    def test_a_valid_estimate_is_answered(self, servo):
        assert np.linalg.norm(servo.ref_qd) > 0.05 and servo.ref_st.state in (0, 2), servo.ref_st.message

    @pytest.mark.parametrize("case, kind, kw", ESTIMATE_CASES, ids=[c for c, *_ in ESTIMATE_CASES])
    def test_a_bad_estimate_is_answered_with_zero(self, servo, case, kind, kw):
        """Each with a valid frame joint state: answered q̇_d = 0."""
        for _ in range(BURST):
            servo.t += F
            servo.frame(servo.t)
            m = _estimate(servo.t, **kw)
            servo.pub_est.publish(m)
            qd, st = servo.answer(stamp_to_ns(m.header.stamp))
            assert np.all(np.isfinite(qd)) and not qd.any(), f"{case}: answered {qd.tolist()} ({st.message})"
            # a bad estimate stops the arm (STOPPED); one stamped where no joint state is leaves it WAITING
            want = ServoStatus.STOPPED if kind == "estimate" else ServoStatus.WAITING
            assert st.state == want, f"{case}: state {st.state} ({st.message}), expected {want}"
            servo.sent[kind] += 1

    @pytest.mark.parametrize(
        "topic, pub, kind, case, over",
        [(*tp, case, over) for tp in JOINT_STATE_TOPICS for case, over in JOINT_STATE_CASES],
        ids=[f"{kind}-{case}" for _t, _p, kind in JOINT_STATE_TOPICS for case, _o in JOINT_STATE_CASES],
    )
    def test_an_estimate_without_a_usable_joint_state_is_answered_with_zero(self, servo, topic, pub, kind, case, over):
        """A bad frame joint state or /joint_states: the estimate has no usable joint state -> q̇_d = 0."""
        for _ in range(BURST):
            servo.t += F
            servo.frame(servo.t, fjs=False)
            getattr(servo, pub).publish(joint_state(servo.t, **over))
            servo.g.spin_for(0.02)
            servo.pub_est.publish(_estimate(servo.t))
            qd, st = servo.answer(servo.t)
            assert np.all(np.isfinite(qd)) and not qd.any(), f"{topic} {case}: answered {qd.tolist()}"
            assert st.state == ServoStatus.WAITING, f"{topic} {case}: state {st.state} ({st.message})"
            servo.sent[kind] += 1

    @pytest.mark.parametrize("case, kw", CLOCK_CASES, ids=CLOCK_IDS)
    def test_a_bad_clock_is_not_taken(self, servo, case, kw):
        """Ignored by the servo's trusted clock: a goal stamped where this clock would have put it is still "from
        the future" afterwards (it would not be, had the servo taken the clock) and is dropped; the next valid
        estimate is answered as before."""
        bad = send_clock_case(servo.g, servo.pub_clock, servo.t, case, kw, servo.sent)
        probe = probe_stamp(bad, servo.t)
        if probe is not None:
            servo.pub_goal.publish(goal(probe, E1_START_SHIFTED))
            servo.sent["goal"] += 1
            servo.g.spin_for(0.3)
        try:
            servo.assert_valid_goal_kept(f"{case}: the goal stamped {probe} ns replaced the valid one")
        except AssertionError:
            servo.pub_goal.publish(_goal(servo.t))  # the valid goal again, for the cases after this one
            raise

    @pytest.mark.parametrize("case, kw", GOAL_CASES, ids=[c for c, _ in GOAL_CASES])
    def test_a_bad_goal_is_dropped(self, servo, case, kw):
        """The valid goal stays: the next valid cycle has the reference cycle's position error."""
        for _ in range(BURST):
            servo.pub_goal.publish(_goal(servo.t, **kw))
            servo.sent["goal"] += 1
        servo.g.spin_for(0.3)
        try:
            servo.assert_valid_goal_kept(f"{case}: a bad goal replaced the valid one")
        except AssertionError:
            servo.pub_goal.publish(_goal(servo.t))
            raise

    def test_no_command_was_ever_non_finite_or_above_the_joint_velocity_limits(self, servo):
        from vs_interfaces.kinematics import ArmKinematics

        vmax = ArmKinematics().velocity_limits
        assert servo.all_cmds
        for c in servo.all_cmds:
            v = np.array(c.velocity)
            assert np.all(np.isfinite(v)) and np.all(np.abs(v) <= vmax + 1e-9), v.tolist()

    def test_alive_every_kind_logged_throttled_and_counted(self, servo):
        g, sent = servo.g, servo.sent
        g.spin_for(0.5)
        assert servo.proc.alive()
        lines = check_throttled(servo.proc.log_path.read_text(), set(sent), time.monotonic() - servo.t0)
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


class SimRig:
    """vs-sim in realtime with the marker from the topic, in its own graph, settled for 4 s of sim time; what it
    publishes (joint states, the ground-truth marker pose, the clock)."""

    def __init__(self, g):
        self.g = g
        self.states: list[JointState] = []
        self.gt_m: list[PoseStamped] = []
        self.sim_now = [0]
        g.node.create_subscription(JointState, TOPICS.joint_states, self.states.append, qos("state"))
        g.node.create_subscription(PoseStamped, TOPICS.gt_w_T_m, self.gt_m.append, qos("state"))
        g.node.create_subscription(
            Clock, TOPICS.clock, lambda m: self.sim_now.__setitem__(0, stamp_to_ns(m.clock)), qos("clock")
        )
        self.pub_cmd = g.publisher(TOPICS.joint_command, JointState, "command")
        self.pub_marker = g.publisher(TOPICS.mobile_w_T_m, PoseStamped, "state")
        self.proc = g.start_node("vs-sim", params={"clock_mode": "realtime", "marker_source": "topic"}, name="sim")
        g.spin_until(
            lambda: (
                self.sim_now[0] > 1 * S
                and self.pub_cmd.get_subscription_count() > 0
                and self.pub_marker.get_subscription_count() > 0
            ),
            STARTUP,
            what="vs-sim running with its subscriptions",
        )
        g.spin_until(lambda: self.sim_now[0] > 4 * S, STARTUP, what="4 s of sim time (the arm settled)")
        self.t0 = time.monotonic()
        self.n_before = len(self.states)
        self.sent: Counter = Counter()

    def after_burst(self, n: int, states: int = 30) -> list[JointState]:
        """The joint states from just before the burst (the first ``n``) until ``states`` more have come."""
        self.g.spin_until(lambda: len(self.states) >= n + states, 30, what=f"{states} joint states after the burst")
        return self.states[max(0, n - 5) :]


def assert_held(held: list[JointState], what: str) -> None:
    qd = np.array([m.velocity for m in held])
    q = np.array([m.position for m in held])
    assert np.abs(qd).max() < 0.01, f"the arm moved on {what}: max |q̇| = {np.abs(qd).max():.4f} rad/s"
    assert np.abs(q - q[0]).max() < 2e-3, f"the arm moved on {what}: max |Δq| = {np.abs(q - q[0]).max():.4f} rad"


@pytest.fixture(scope="class")
def sim(shared_ros_graph):
    return SimRig(shared_ros_graph)


class TestSim:
    @pytest.mark.parametrize("case, kind, kw", COMMAND_CASES, ids=[c for c, *_ in COMMAND_CASES])
    def test_a_bad_command_does_not_move_the_arm(self, sim, case, kind, kw):
        n = len(sim.states)
        for _ in range(BURST):
            m = JointState()
            m.header.stamp = ns_to_stamp(max(0, sim.sim_now[0] + kw.get("stamp", 0)))
            if "sec" in kw:
                m.header.stamp.sec = kw["sec"]
            m.name, m.velocity = kw["name"], [float(v) for v in kw["velocity"]]
            sim.pub_cmd.publish(m)
            sim.sent[kind] += 1
            sim.g.spin_for(0.03)
        assert_held(sim.after_burst(n), case)

    @pytest.mark.parametrize("case, kw", MARKER_CASES, ids=[c for c, _ in MARKER_CASES])
    def test_a_bad_marker_pose_is_not_placed(self, sim, case, kw):
        n = len(sim.states)
        for _ in range(BURST):
            sim.pub_marker.publish(_marker(sim.sim_now[0], **kw))
            sim.sent["marker_pose"] += 1
            sim.g.spin_for(0.03)
        assert_held(sim.after_burst(n), case)
        # no marker was placed from a bad pose (ground truth shows only valid poses, and none was sent yet)
        assert not sim.gt_m, f"{case}: a bad marker pose was rendered: {sim.gt_m[-1]}"

    def test_the_arm_held_through_the_whole_barrage(self, sim):
        sim.g.spin_for(1.5)
        held = sim.states[max(0, sim.n_before - 10) :]
        assert len(held) > 50
        assert_held(held, "the bad commands and marker poses")
        assert not sim.gt_m, f"a bad marker pose was rendered: {sim.gt_m[-1] if sim.gt_m else None}"

    def test_a_valid_marker_pose_and_a_valid_command_are_still_served(self, sim):
        g, states = sim.g, sim.states
        sim.pub_marker.publish(_marker(sim.sim_now[0]))
        g.spin_until(lambda: len(sim.gt_m) > 0, 30, what="the valid marker pose rendered")
        assert sim.gt_m[-1].pose.position.x == pytest.approx(1.3)
        # ... and a valid command still moves the arm: W2 at 0.3 rad/s for 0.5 s (commands act on arrival in
        # realtime; each is stamped now, so it is fresh), the other joints at 0
        w2 = SEVEN.index("W2")
        n_valid = len(states)
        q_w2_before = states[-1].position[w2]
        for _ in range(25):
            m = JointState()
            m.header.stamp = ns_to_stamp(sim.sim_now[0])
            m.name, m.velocity = SEVEN, [0.3 if k == w2 else 0.0 for k in range(7)]
            sim.pub_cmd.publish(m)
            g.spin_for(0.02)
        moved = states[n_valid:]
        peak_w2 = max(abs(m.velocity[w2]) for m in moved)
        others = max(abs(v) for m in moved for k, v in enumerate(m.velocity) if k != w2)
        assert peak_w2 > 0.1, f"a valid command after the bad ones did not move W2 (peak |q̇_W2| {peak_w2:.4f} rad/s)"
        assert abs(moved[-1].position[w2] - q_w2_before) > 0.01 and others < 0.05

    def test_alive_every_kind_logged_throttled_and_counted(self, sim):
        assert sim.proc.alive()
        lines = check_throttled(sim.proc.log_path.read_text(), set(sim.sent), time.monotonic() - sim.t0)
        counted = assert_counted(sim.g, "vs_sim", sim.sent)
        print("vs-sim bad inputs sent per kind:", dict(sim.sent), "log lines:", dict(lines), "counted:", counted)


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


class RecognitionRig:
    """vs-recognition in its own graph, fed by the test (RecognitionInputs) with the marker rendered at E1's start;
    every estimate it published, by stamp, and the stamps of every bad pair sent."""

    def __init__(self, g, scene_images):
        self.g = g
        rig, (self.left, self.right) = scene_images
        self.inp = RecognitionInputs(g, rig, self.left, self.right)
        self.estimates: dict[int, PoseEstimate] = {}
        sub = g.node.create_subscription(
            PoseEstimate,
            TOPICS.pose_estimate,
            lambda m: self.estimates.setdefault(stamp_to_ns(m.header.stamp), m),
            qos("state"),
        )
        self.proc = g.start_node("vs-recognition", name="rec")
        self.failures = FailureLedger(g, "vs_recognition")
        self.inp.wait_subscribed(
            lambda: sub.get_publisher_count() > 0 and self.inp.pub_clock.get_subscription_count() > 0
        )
        self.t0 = time.monotonic()
        self.t = 100 * F
        self.inp.infos(self.t)
        self.inp.frame(self.t)
        self.gen0 = self.served(self.t).generation
        self.bad_stamps: list[int] = []
        self.sent: Counter = Counter()

    def served(self, t):
        self.g.spin_until(lambda: t in self.estimates, 30, what=f"the estimate stamped {t}")
        return self.estimates[t]

    def next_pair_served(self, *, infos: bool = False) -> PoseEstimate:
        """A valid pair at the next frame (with valid camera infos before it when ``infos``) is served."""
        self.t += F
        if infos:
            self.inp.infos(self.t)
            self.g.spin_for(0.2)
        self.inp.frame(self.t)
        return self.served(self.t)

    def assert_none_leaked(self, since: int, case: str) -> None:
        leaked = sorted(set(self.bad_stamps[since:]) & set(self.estimates))
        assert not leaked, f"{case}: estimates were published for the bad pairs stamped {leaked}"


def _stamped(img: Image, sec: int, nanosec: int) -> Image:
    img.header.stamp.sec, img.header.stamp.nanosec = sec, nanosec
    return img


@pytest.fixture(scope="class")
def recognition(shared_ros_graph, scene_images):
    return RecognitionRig(shared_ros_graph, scene_images)


REC_JOINT_STATE_CASES = [
    (case, over)
    for case, over in JOINT_STATE_CASES
    # the recogniser takes q, q̇ as measured: the two absurd-magnitude cases are not bad input for it
    if case not in ("velocity_absurd_1e9", "position_absurd_1e6_rad")
]


class TestRecognition:
    @pytest.mark.parametrize("case", IMAGE_CASES)
    def test_a_bad_image_gets_no_estimate(self, recognition, case):
        """One bad image per pair, left or right; the next valid pair is served."""
        r, since = recognition, len(recognition.bad_stamps)
        for k in range(BURST):
            r.t += F
            li, ri = r.inp.images(r.t)
            if k % 2:
                r.inp.frame(r.t, r_img=_bad_image(ri, case))
            else:
                r.inp.frame(r.t, l_img=_bad_image(li, case))
            r.bad_stamps.append(r.t)
            r.sent["frame_id" if case == "frame_id_unknown" else "frame"] += 1
        r.next_pair_served()
        r.assert_none_leaked(since, case)

    @pytest.mark.parametrize("case, kind", PAIR_CASES, ids=[c for c, _ in PAIR_CASES])
    def test_a_bad_pair_gets_no_estimate(self, recognition, case, kind):
        """Whole-pair cases; the next valid pair is served (and makes lone images unpairable)."""
        r, since = recognition, len(recognition.bad_stamps)
        inp, imgs, frame = r.inp, r.inp.images, r.inp.frame
        for _ in range(BURST):
            r.t += F
            t = r.t
            li, ri = imgs(t)
            half = [
                ndarray_to_image(np.ascontiguousarray(a[::2, ::2]), ns_to_stamp(t), f)
                for a, f in ((r.left, FRAME_CAMERA_LEFT), (r.right, FRAME_CAMERA_RIGHT))
            ]
            if case == "left_right_sizes_differ":
                frame(t, r_img=half[1])
            elif case == "pair_smaller_than_camera_info":
                frame(t, l_img=half[0], r_img=half[1])
            elif case == "stamp_far_future":
                far = t + 1_000_000 * S
                fl, fr = imgs(far)
                frame(t, l_img=fl, r_img=fr)
                r.bad_stamps.append(far)
            elif case == "stamp_older_than_last_pair":
                ol, orr = imgs(50 * F)
                frame(t, l_img=ol, r_img=orr)
                r.bad_stamps.append(50 * F)
            elif case in ("right_image_never_comes", "left_image_never_comes"):
                inp.pub_clock.publish(clock(t // S, t % S))
                inp.pubs["left" if case.startswith("right") else "right"].publish(
                    li if case.startswith("right") else ri
                )
                r.g.spin_for(0.05)
            elif case == "left_right_stamps_differ":  # the right image half a frame later: no partner either
                frame(t, r_img=imgs(t + F // 2)[1])
                r.bad_stamps.append(t + F // 2)
            elif case == "left_image_twice":  # the second left image of a stamp is dropped; the pair is served
                inp.pubs["left"].publish(imgs(t)[0])
                frame(t)
                r.served(t)
                r.sent[kind] += 1
                continue
            elif case == "stamp_negative":
                frame(t, l_img=_stamped(li, -1, 0), r_img=_stamped(ri, -1, 0))
            elif case == "nanosec_not_normalised":
                sec = t // S
                frame(t, l_img=_stamped(li, sec, 2_000_000_000), r_img=_stamped(ri, sec, 2_000_000_000))
                r.bad_stamps.append(sec * S + 2_000_000_000)
            elif case == "frame_ids_swapped":
                li.header.frame_id, ri.header.frame_id = FRAME_CAMERA_RIGHT, FRAME_CAMERA_LEFT
                frame(t, l_img=li, r_img=ri)
            r.bad_stamps.append(t)
            r.sent[kind] += 1
        r.next_pair_served()
        r.assert_none_leaked(since, case)

    @pytest.mark.parametrize("case, kind", INFO_CASES, ids=[c for c, _ in INFO_CASES])
    def test_bad_camera_infos_skip_the_pair_until_valid_ones_come(self, recognition, case, kind):
        """The pair after bad camera infos is skipped (``frame_id``: the infos are dropped on arrival and the valid
        ones before them stay in use); with valid infos again the next pair is served."""
        r, since = recognition, len(recognition.bad_stamps)
        for _ in range(BURST):
            r.t += F
            r.inp.infos(r.t, lambda l_, r_: _bad_infos(l_, r_, case))
            r.g.spin_for(0.05)
            r.inp.frame(r.t)
            if kind != "frame_id":  # stored; the pair that needs them is skipped (frame_id: dropped on arrival)
                r.bad_stamps.append(r.t)
            r.sent[kind] += 1
        r.next_pair_served(infos=True)
        r.assert_none_leaked(since, case)
        if kind == "frame_id":  # dropped on arrival: each pair of the burst was served with the valid infos
            assert all(t in r.estimates for t in range(r.t - BURST * F, r.t, F)), case

    @pytest.mark.parametrize("case, over", REC_JOINT_STATE_CASES, ids=[c for c, _ in REC_JOINT_STATE_CASES])
    def test_a_bad_frame_joint_state_is_rejected_and_the_pair_still_served(self, recognition, case, over):
        """Rejected; the pair is still served (MFF skipped for it or the next)."""
        r = recognition
        stamps = []
        for _ in range(BURST):
            r.t += F
            r.inp.frame(r.t, js=joint_state(r.t, **over))
            stamps.append(r.t)
            r.sent["joint_state"] += 1
        for ts in stamps:
            r.served(ts)

    @pytest.mark.parametrize("case, kw", CLOCK_CASES, ids=CLOCK_IDS)
    def test_a_bad_clock_is_not_taken(self, recognition, case, kw):
        """Ignored by the trusted clock: a pair stamped where this clock would have put it is still "from the
        future" afterwards (it would not be, had the node taken the clock) and gets no estimate; the next valid
        pair is served."""
        r, since = recognition, len(recognition.bad_stamps)
        bad = send_clock_case(r.g, r.inp.pub_clock, r.t, case, kw, r.sent)
        probe = probe_stamp(bad, r.t)
        if probe is not None:
            fl, fr = r.inp.images(probe)
            r.inp.pubs["left"].publish(fl)
            r.inp.pubs["right"].publish(fr)
            r.bad_stamps.append(probe)
            r.sent["future_stamp"] += 1
            r.g.spin_for(0.3)
        r.next_pair_served()
        r.assert_none_leaked(since, case)

    def test_no_bad_pair_got_an_estimate_or_consumed_a_generation(self, recognition):
        r = recognition
        last = r.next_pair_served(infos=True)
        r.g.spin_for(1.0)
        r.assert_none_leaked(0, "every case")
        assert last.generation == r.gen0 + len(r.estimates) - 1, "a bad pair consumed a generation"
        assert all(
            np.isfinite([e.pose.position.x, e.pose.position.y, e.pose.position.z]).all() for e in r.estimates.values()
        )

    def test_alive_every_kind_logged_throttled_and_counted(self, recognition):
        r = recognition
        assert r.proc.alive()
        kinds = set(r.sent) | ({"mff_skipped"} if r.sent["joint_state"] else set())
        lines = check_throttled(r.proc.log_path.read_text(), kinds, time.monotonic() - r.t0)
        counted = assert_counted(r.g, "vs_recognition", r.sent)
        print(
            "vs-recognition bad inputs sent per kind:",
            dict(r.sent),
            "log lines:",
            dict(lines),
            "counted:",
            counted,
            "estimates:",
            len(r.estimates),
        )


# --------------------------------------------------------------------------------------------------------
# vs-mobile-target: its only input is /clock
# --------------------------------------------------------------------------------------------------------
class MobileRig:
    """vs-mobile-target in its own graph (its only input is /clock), with its pose for t = 1 s published."""

    def __init__(self, g):
        self.g = g
        self.poses: list[PoseStamped] = []
        sub = g.node.create_subscription(PoseStamped, TOPICS.mobile_w_T_m, self.poses.append, qos("state"))
        self.pub_clock = g.publisher(TOPICS.clock, Clock, "clock")
        self.proc = g.start_node("vs-mobile-target", name="mobile")
        self.failures = FailureLedger(g, "vs_mobile_target")
        g.spin_until(
            lambda: self.pub_clock.get_subscription_count() > 0 and sub.get_publisher_count() > 0,
            STARTUP,
            what="vs-mobile-target's topics",
        )
        g.spin_for(0.5)
        self.t0 = time.monotonic()
        self.t = S
        self.pub_clock.publish(Clock(clock=ns_to_stamp(self.t)))
        g.spin_until(lambda: len(self.poses) >= 1, 30, what="the pose for t = 1 s")
        self.sent: Counter = Counter()

    def stamps(self) -> list[int]:
        return [stamp_to_ns(p.header.stamp) for p in self.poses]


@pytest.fixture(scope="class")
def mobile(shared_ros_graph):
    return MobileRig(shared_ros_graph)


class TestMobileTarget:
    def test_a_valid_clock_gets_its_pose(self, mobile):
        assert mobile.stamps()[:1] == [S]

    @pytest.mark.parametrize("case, kw", CLOCK_CASES, ids=CLOCK_IDS)
    def test_a_bad_clock_gets_no_pose_and_the_next_valid_one_is_served(self, mobile, case, kw):
        g, before = mobile.g, mobile.stamps()
        send_clock_case(g, mobile.pub_clock, mobile.t, case, kw, mobile.sent)
        g.spin_for(0.5)
        assert mobile.stamps() == before, f"{case}: poses published for bad clocks: {mobile.stamps()[len(before) :]}"
        mobile.t += F
        mobile.pub_clock.publish(Clock(clock=ns_to_stamp(mobile.t)))
        g.spin_until(lambda: len(mobile.poses) > len(before), 30, what="the pose for the next valid clock")
        assert mobile.stamps()[len(before) :] == [mobile.t]

    def test_alive_every_kind_logged_throttled_and_counted(self, mobile):
        assert mobile.proc.alive()
        text = mobile.proc.log_path.read_text()
        lines = tagged_lines(text)
        if mobile.sent:
            assert lines["clock"] >= 1, dict(lines)
        assert not any(k.startswith("callback:") for k in lines), dict(lines)  # nothing raised
        assert all(n <= 1 + math.ceil((time.monotonic() - mobile.t0) / THROTTLE_PERIOD) for n in lines.values()), dict(
            lines
        )
        # every bad clock counted (by the node's TrustedClock)
        counted = assert_counted(mobile.g, "vs_mobile_target", mobile.sent)
        print(
            "vs-mobile-target bad clocks sent per kind:",
            dict(mobile.sent),
            "log lines:",
            dict(lines),
            "counted:",
            counted,
        )
