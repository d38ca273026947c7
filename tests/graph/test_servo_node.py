"""vs-servo as a real process: the test plays vs_sim (/clock, frame joint states) and the recogniser
(PoseEstimate) and checks every answer: stamped with the frame it answers, equal to the pure core's
q̇_d, zero while the target is lost, on a malformed estimate, and without a joint state; the joint-state
fallback and the wait for a late frame joint state; the goal topic; refusing bad parameters."""

from __future__ import annotations

import time

import numpy as np
import pytest
from geometry_msgs.msg import PoseStamped
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState

from vs_interfaces import se3
from vs_interfaces.contract import FRAME_CAMERA, JOINT_NAMES, TOPICS, qos
from vs_interfaces.conversions import arrays_to_joint_state, ns_to_stamp, pose_to_se3, se3_to_pose, stamp_to_ns
from vs_interfaces.kinematics import ArmKinematics
from vs_interfaces.paper import E1_START_C_PSI_M
from vs_interfaces.params import resolve
from vs_servo import params as P
from vs_servo.control import ServoController, ServoParams, StatusCode
from vs_servo.goals import ConstantGoal

pytestmark = pytest.mark.graph

E1_START = list(E1_START_C_PSI_M)
S = 1_000_000_000


class Rig:
    """The test's side of the graph: fake sim + fake recogniser, and what vs-servo answers."""

    def __init__(self, g):
        from vs_interfaces.msg import PoseEstimate, ServoStatus

        self.g, self.PoseEstimate = g, PoseEstimate
        self.commands: dict[int, JointState] = {}
        self.status: dict[int, object] = {}
        self.goals: dict[int, PoseStamped] = {}
        g.node.create_subscription(
            JointState,
            TOPICS.joint_command,
            lambda m: self.commands.__setitem__(stamp_to_ns(m.header.stamp), m),
            qos("command"),
        )
        g.node.create_subscription(
            ServoStatus,
            TOPICS.servo_status,
            lambda m: self.status.__setitem__(stamp_to_ns(m.header.stamp), m),
            qos("state"),
        )
        g.node.create_subscription(
            PoseStamped,
            TOPICS.servo_active_goal,
            lambda m: self.goals.__setitem__(stamp_to_ns(m.header.stamp), m),
            qos("state"),
        )
        self.pub_clock = g.publisher(TOPICS.clock, Clock, "clock")
        self.pub_frame_js = g.publisher(TOPICS.frame_joint_states, JointState, "sensor")
        self.pub_js = g.publisher(TOPICS.joint_states, JointState, "state")
        self.pub_est = g.publisher(TOPICS.pose_estimate, PoseEstimate, "state")
        self.pub_goal = g.publisher(TOPICS.servo_goal, PoseStamped, "state")

    def clock(self, ns):
        self.pub_clock.publish(Clock(clock=ns_to_stamp(ns)))

    def frame_js(self, ns, q, topic="frame"):
        msg = arrays_to_joint_state(ns_to_stamp(ns), position=q, velocity=np.zeros(7), effort=np.zeros(7))
        (self.pub_frame_js if topic == "frame" else self.pub_js).publish(msg)

    def estimate(self, ns, c_psi_m=E1_START, *, valid=True, fitness=0.9, quat=None):
        m = self.PoseEstimate()
        m.header.stamp = ns_to_stamp(ns)
        m.header.frame_id = FRAME_CAMERA
        m.pose = se3_to_pose(se3.psi_to_se3(c_psi_m))
        if quat is not None:
            m.pose.orientation.x, m.pose.orientation.y, m.pose.orientation.z, m.pose.orientation.w = quat
        m.fitness, m.valid, m.estimator = fitness, valid, "ga"
        self.pub_est.publish(m)

    def frame(self, ns, q, *, settle=0.2, **estimate_kw):
        """One frame as the sim and the recogniser send it (/clock, the frame joint state, ``settle`` s later
        its estimate): vs-servo's answer (q̇_d, status)."""
        self.clock(ns)
        self.frame_js(ns, q)
        self.g.spin_for(settle)
        self.estimate(ns, **estimate_kw)
        return self.answer(ns)

    def answer(self, ns, timeout=30.0):
        self.g.spin_until(
            lambda: ns in self.commands and ns in self.status,
            timeout,
            what=f"vs-servo's answer to the estimate stamped {ns / S:.3f} s",
        )
        cmd = self.commands[ns]
        assert list(cmd.name) == list(JOINT_NAMES)
        return np.array(cmd.velocity), self.status[ns]

    def wait_connected(self):
        pubs = (self.pub_est, self.pub_frame_js, self.pub_js, self.pub_clock)
        self.g.spin_until(
            lambda: (
                all(p.get_subscription_count() > 0 for p in pubs)
                and self.g.node.count_publishers(TOPICS.joint_command) > 0
            ),
            60,
            what="vs-servo's subscriptions and publishers",
        )
        self.g.spin_for(0.5)


def expected(kin, q, c_psi_m=E1_START, goal=P.E1_GOAL_C_PSI_M):
    values = resolve(P.SPECS, {})
    c = ServoController(ServoParams.from_values(values, kin.lower, kin.upper, kin.velocity_limits), kin.w_J_c)
    return c.step(se3.psi_to_se3(c_psi_m), 1.0, ConstantGoal(goal).sample(0.0), q, kin.w_T_c(q).rotation, kin.w_J_c(q))


def test_servo_node_answers_every_estimate(ros_graph):
    kin = ArmKinematics()
    rig = Rig(ros_graph)
    ros_graph.start_node("vs-servo", name="servo")
    rig.wait_connected()
    q = kin.q_e0.copy()

    # 1. a frame joint state and its estimate: the core's q̇_d, stamped with the frame
    t = 1 * S
    q_dot, st = rig.frame(t, q)
    ref = expected(kin, q)
    assert np.allclose(q_dot, ref.q_dot_d, atol=1e-12) and np.linalg.norm(q_dot) > 0.1
    assert st.state == int(ref.status) and st.state in (StatusCode.TRACKING, StatusCode.LIMIT)
    assert np.allclose([st.position_error.x, st.position_error.y, st.position_error.z], ref.position_error)
    assert list(st.joint_names) == list(JOINT_NAMES) and np.allclose(st.q_dot_d, q_dot)
    assert st.header.frame_id == FRAME_CAMERA and st.condition_number > 1.0

    # 2. the estimate comes before its frame joint state: vs-servo waits for it (exact match)
    t = 2 * S
    q2 = q + 0.01
    rig.clock(t)
    rig.estimate(t)
    ros_graph.spin_for(0.01)
    rig.frame_js(t, q2)
    q_dot, st = rig.answer(t)
    assert np.allclose(q_dot, expected(kin, q2).q_dot_d, atol=1e-12)

    # 3. lost target: flagged invalid / low fitness / too old -> q̇_d = 0, HOLDING_LOST_TARGET
    for k, kw in enumerate([dict(valid=False), dict(fitness=0.2)]):
        t = (3 + k) * S
        q_dot, st = rig.frame(t, q, settle=0.1, **kw)
        assert not q_dot.any() and st.state == StatusCode.HOLDING_LOST_TARGET, st.message
    t_old, t_now = 5 * S, 6 * S
    rig.frame_js(t_old, q)
    rig.clock(t_now)
    ros_graph.spin_for(0.2)
    rig.estimate(t_old)
    q_dot, st = rig.answer(t_old)
    assert not q_dot.any() and st.state == StatusCode.HOLDING_LOST_TARGET and "old" in st.message

    # 4. a malformed estimate (not a unit quaternion) is answered with zero, STOPPED; the node lives on
    t = 7 * S
    q_dot, st = rig.frame(t, q, settle=0.1, quat=(0.0, 0.0, 0.0, 2.0))
    assert not q_dot.any() and st.state == StatusCode.STOPPED and "unit quaternion" in st.message

    # 5. no joint state at all for that frame: answered with zero, WAITING
    t = 8 * S
    rig.clock(t)
    ros_graph.spin_for(0.1)
    rig.estimate(t)
    q_dot, st = rig.answer(t)
    assert not q_dot.any() and st.state == StatusCode.WAITING

    # 6. fallback: only /joint_states, 10 ms off the frame (within joint_state_tolerance)
    t = 9 * S
    rig.clock(t)
    rig.frame_js(t - 10_000_000, q, topic="joint_states")
    ros_graph.spin_for(0.2)
    rig.estimate(t)
    q_dot, st = rig.answer(t)
    assert np.allclose(q_dot, expected(kin, q).q_dot_d, atol=1e-12)
    assert ros_graph.nodes["servo"].alive()


def test_servo_node_goal_topic_and_bad_parameters(ros_graph_factory):
    kin = ArmKinematics()
    other = ros_graph_factory()  # the refusing node in a graph of its own (its exit is expected there)
    bad = other.start_node("vs-servo", params={"k_pp": -1.0}, name="bad")
    ros_graph = ros_graph_factory()
    rig = Rig(ros_graph)
    ros_graph.start_node("vs-servo", params={"goal_mode": "topic"}, name="servo")
    rig.wait_connected()
    ros_graph.spin_until(lambda: rig.pub_goal.get_subscription_count() > 0, 60, what="vs-servo's goal subscription")
    q = kin.q_e0.copy()
    t = 1 * S
    q_dot, st = rig.frame(t, q)
    assert not q_dot.any() and st.state == StatusCode.WAITING and "goal" in st.message  # no goal yet
    goal = [0.02, 0.0, 0.95, 0.0, 0.05, 0.0]
    rig.pub_goal.publish(PoseStamped(header=rig.commands[t].header, pose=se3_to_pose(se3.psi_to_se3(goal))))
    ros_graph.spin_for(0.3)
    t = 2 * S
    q_dot, st = rig.frame(t, q)
    assert np.allclose(q_dot, expected(kin, q, goal=goal).q_dot_d, atol=1e-12)
    ros_graph.spin_until(lambda: t in rig.goals, 30, what="the active goal of the frame")
    assert np.allclose(se3.se3_to_psi(pose_to_se3(rig.goals[t].pose)), goal)
    assert 1 * S not in rig.goals  # no goal yet at the first frame: none published
    deadline = time.monotonic() + 60
    while bad.alive() and time.monotonic() < deadline:
        time.sleep(0.1)
    assert bad.returncode == 2
    assert "refusing to start" in bad.log_path.read_text() and "k_pp" in bad.log_path.read_text()
