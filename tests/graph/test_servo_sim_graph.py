"""vs-sim + vs-servo in lockstep, the test itself playing the recogniser: it republishes the ground-truth
ᶜT_M (allowed in tests) as a valid PoseEstimate with the same stamp. E1 from ᶜψ_M(0) = [−70, 70, 1000 mm,
0.1, −0.2, 0.12] to ᶜᵈψ_M = [0, 10, 900 mm, 0, 0, 0]; the error is measured on the ground truth.

The hand starts at ʷT_E0 moved 0.25 m towards the base (``kinematic_loop.e1_setup``): from ʷT_E0 itself the
E1 goal is out of the PA-10's reach (see vs_servo/README.md)."""

from __future__ import annotations

import numpy as np
import pytest
from geometry_msgs.msg import PoseStamped
from sensor_msgs.msg import JointState
from sim_setup import start_blind_lockstep_sim, truth_as_estimate

from vs_analysis.history import History
from vs_analysis.kinematic_loop import e1_setup
from vs_analysis.metrics import settling
from vs_interfaces import se3
from vs_interfaces.contract import TOPICS, qos
from vs_interfaces.conversions import pose_to_se3, stamp_to_ns
from vs_interfaces.kinematics import ArmKinematics
from vs_servo import params as P
from vs_servo.control import StatusCode

pytestmark = pytest.mark.graph

S = 1_000_000_000
RUN_S = 7.0


def test_e1_lockstep_with_vs_sim_settles(ros_graph):
    from vs_interfaces.msg import PoseEstimate, ServoStatus

    kin = ArmKinematics()
    q0, _ = e1_setup(kin)
    g = ros_graph
    pub = g.publisher(TOPICS.pose_estimate, PoseEstimate, "state")
    truth: dict[int, np.ndarray] = {}  # stamp -> true ψ of ᶜT_{C,Cd}
    status: dict[int, ServoStatus] = {}
    commands: dict[int, JointState] = {}
    goals: dict[int, PoseStamped] = {}
    cd_T_m_inv = se3.psi_to_se3(P.E1_GOAL_C_PSI_M).inverse()

    def on_truth(msg: PoseStamped) -> None:  # the test's "recogniser": ground truth, fitness 0.9
        pub.publish(truth_as_estimate(msg))
        truth[stamp_to_ns(msg.header.stamp)] = se3.se3_to_psi(pose_to_se3(msg.pose) * cd_T_m_inv)

    g.node.create_subscription(PoseStamped, TOPICS.gt_c_T_m, on_truth, qos("state"))
    g.node.create_subscription(
        ServoStatus, TOPICS.servo_status, lambda m: status.__setitem__(stamp_to_ns(m.header.stamp), m), qos("state")
    )
    g.node.create_subscription(
        JointState, TOPICS.joint_command, lambda m: commands.__setitem__(stamp_to_ns(m.header.stamp), m), qos("command")
    )
    g.node.create_subscription(
        PoseStamped, TOPICS.servo_active_goal, lambda m: goals.__setitem__(stamp_to_ns(m.header.stamp), m), qos("state")
    )
    g.start_node("vs-servo", name="servo")
    sim = start_blind_lockstep_sim(g, q0)
    g.spin_until(lambda: any(t >= RUN_S * S for t in truth), timeout=600, what=f"{RUN_S} s of sim time in lockstep")
    g.spin_for(0.5)

    stamps = np.array(sorted(t for t in truth if t <= RUN_S * S))
    t = stamps * 1e-9
    err = np.array([truth[s] for s in stamps])
    assert np.allclose(err[0], [0.259, 0.278, 0.189, 0.1, -0.2, 0.12], atol=2e-3)  # E1's start error
    # every frame was answered by vs-servo, with a command and a status stamped like the frame
    assert all(s in commands and s in status and s in goals for s in stamps[:-1])
    assert np.allclose(se3.se3_to_psi(pose_to_se3(goals[stamps[0]].pose)), P.E1_GOAL_C_PSI_M)  # the goal used
    states = {status[s].state for s in stamps[:-1]}
    assert states <= {StatusCode.TRACKING, StatusCode.LIMIT}, states
    assert "missed_command" not in sim.log_path.read_text()

    pe, oe = np.linalg.norm(err[:, :3], axis=1), np.linalg.norm(err[:, 3:], axis=1)
    settled = settling(History(t, {"c_psi_err": err}), "c_psi_err")["all_s"]  # the analysis' definition
    assert settled is not None, f"not settled after {RUN_S} s: |dr| {pe[-1] * 1e3:.1f} mm, |deps| {oe[-1]:.4f}"
    print(
        f"\nE1 in lockstep (vs-sim + vs-servo, ground-truth poses): settling time {settled:.2f} s "
        f"(each component within 5 mm / 0.005); final |dr| {pe[-1] * 1e3:.2f} mm, |deps| {oe[-1]:.5f}"
    )
    assert settled <= 5.0
    assert pe[-1] < 1e-3 and oe[-1] < 1e-3
    # no overshoot: the position error never grows by more than numerical noise
    assert np.all(np.diff(pe) <= 2e-4)
