"""Faults of the arm's own world (issue #17, item 6): a goal beyond the PA-10's reach, through the elbow-extension
singularity, one through the wrist singularity, and back into reach -- over DDS with the real vs-sim (lockstep)
and vs-servo (``goal_mode:=topic``).

The test plays the recogniser (the ground-truth ᶜT_M republished as a valid estimate with its stamp, allowed in
tests) and publishes the goal on /servo/goal: from frame 0 a faulty goal (``FAULTY_GOALS``: the camera 0.3 m
from the marker -- the hand would have to reach ~0.6 m beyond the E1 start, the arm stretches to its elbow
singularity; or tilted 60° about x_C around the marker, the path through W1 = 0); from T_SWITCH on, E1's goal
ᶜᵈψ_M = [0, 10, 900 mm, 0, 0, 0] (in reach).

What vs_servo does (vs_servo/README.md, "Beyond reach"): the condition number κ of ʷJ_C rises as the elbow
stretches; above ``singularity_slowdown`` (17) motion *towards* the singularity is slowed linearly, at
``singularity_stop`` (30) it stops (velocity_scale 0, status LIMIT); joints near their limits are slowed
(``joint_limit_margin``) and the joint velocities clamped. Asserted here, measured on /servo/status and
/joint_states: LIMIT with the singularity named, κ near the stop, the scale falling to ~0, the arm at rest for
the last REST_CHECK_S before the switch, no joint beyond its URDF limit at any time, and -- the goal back in
reach -- the error settling (each component within 5 mm / 0.005) within RECOVER_WITHIN_S."""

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
from vs_interfaces.paper import E1_GOAL_C_PSI_M
from vs_servo import params as P
from vs_servo.control import StatusCode
from vs_testing.node_inputs import goal
from vs_testing.results import record_case

pytestmark = pytest.mark.graph

S = 1_000_000_000
#: ᶜᵈψ_M of the faulty goals: the camera 0.3 m from the marker (the elbow stretches to its singularity), and the
#: camera tilted 60° about x_C (ε1 = 0.5) around the marker: W1 would have to pass 0 (the wrist singularity)
FAULTY_GOALS = {
    "beyond_reach": [0.0, 0.010, 0.300, 0.0, 0.0, 0.0],
    "through_the_wrist_singularity": [0.0, 0.010, 0.900, 0.5, 0.0, 0.0],
}
T_SWITCH_S = 3.0  # sim s: the goal returns into reach
RUN_S = T_SWITCH_S + 5.5
REST = 0.01  # rad/s: every joint slower than this = at rest
REST_CHECK_S = 0.5  # sim s before the switch in which the stopped arm must be at rest
RECOVER_WITHIN_S = 5.0  # sim s after the switch (the kinematic loop: 3.4 s)
STOP_KAPPA = next(s.default for s in P.SPECS if s.name == "singularity_stop")


@pytest.mark.parametrize("case", sorted(FAULTY_GOALS))
def test_unreachable_goal_stops_at_the_singularity_and_recovers(ros_graph, case):
    from vs_interfaces.msg import PoseEstimate, ServoStatus

    kin = ArmKinematics()
    q0, _ = e1_setup(kin)
    g = ros_graph
    pub_est = g.publisher(TOPICS.pose_estimate, PoseEstimate, "state")
    pub_goal = g.publisher(TOPICS.servo_goal, PoseStamped, "state")
    truth: dict[int, PoseStamped] = {}
    status: dict[int, ServoStatus] = {}
    states: list[JointState] = []
    switched: list[int] = []

    def on_truth(msg: PoseStamped) -> None:  # the test's "recogniser"; the goal returns at T_SWITCH_S
        t = stamp_to_ns(msg.header.stamp)
        if t >= T_SWITCH_S * S and not switched:
            pub_goal.publish(goal(t, list(E1_GOAL_C_PSI_M)))
            switched.append(t)
        pub_est.publish(truth_as_estimate(msg))
        truth[t] = msg

    g.node.create_subscription(PoseStamped, TOPICS.gt_c_T_m, on_truth, qos("state"))
    g.node.create_subscription(
        ServoStatus, TOPICS.servo_status, lambda m: status.__setitem__(stamp_to_ns(m.header.stamp), m), qos("state")
    )
    g.node.create_subscription(JointState, TOPICS.joint_states, states.append, qos("state"))
    g.start_node("vs-servo", name="servo", params={"goal_mode": "topic"})
    g.spin_until(lambda: pub_goal.get_subscription_count() > 0, 120, what="vs-servo's goal subscription")
    pub_goal.publish(goal(0, FAULTY_GOALS[case]))
    g.spin_for(0.5)
    sim = start_blind_lockstep_sim(g, q0)
    g.spin_until(lambda: any(t >= RUN_S * S for t in truth), timeout=900, what=f"{RUN_S} s of sim time in lockstep")
    g.spin_for(0.5)

    frames = np.array(sorted(t for t in truth if t <= RUN_S * S and t in status))
    t_switch = switched[0]
    before = frames[(frames < t_switch) & (frames >= 0.3 * S)]  # phase 1 once the arm got going
    after = frames[frames > t_switch]
    st = {t: status[t] for t in frames}
    assert len(before) > 60 and len(after) > 150 and "missed_command" not in sim.log_path.read_text()

    # 1. beyond reach: LIMIT, the singularity named, kappa up to the stop, the scale down to ~0
    limit = [t for t in before if st[t].state == StatusCode.LIMIT]
    kappa = np.array([st[t].condition_number for t in before])
    scale = np.array([st[t].velocity_scale for t in before])
    assert len(limit) >= 0.9 * len(before), {int(st[t].state) for t in before}
    assert any("singular" in st[t].message for t in limit), st[limit[-1]].message
    assert kappa.max() >= 0.9 * STOP_KAPPA and scale[-10:].max() < 0.05, (kappa.max(), scale[-10:])
    e_before = np.linalg.norm(
        [[st[t].position_error.x, st[t].position_error.y, st[t].position_error.z] for t in before[-10:]], axis=1
    )
    assert e_before.min() > 0.1, "the unreachable goal was reached?"
    # ... and the arm at rest once it cannot move further (measured on /joint_states)
    js_t = np.array([stamp_to_ns(m.header.stamp) for m in states])
    qd = np.array([list(m.velocity) for m in states])
    q = np.array([list(m.position) for m in states])
    rest_window = (js_t >= t_switch - REST_CHECK_S * S) & (js_t < t_switch)
    assert rest_window.sum() > 10 and np.abs(qd[rest_window]).max() < REST, np.abs(qd[rest_window]).max()

    # 2. no joint beyond its URDF limit, ever
    over = (q < kin.lower - 1e-6) | (q > kin.upper + 1e-6)
    assert not over.any(), f"joints beyond their limits: {np.argwhere(over)[:5].tolist()}"

    # 3. the goal back in reach: it recovers -- tracking again, the error settles
    assert all(st[t].state in (StatusCode.TRACKING, StatusCode.LIMIT) for t in after)
    cd_T_m_inv = se3.psi_to_se3(E1_GOAL_C_PSI_M).inverse()
    err = np.array([se3.se3_to_psi(pose_to_se3(truth[t].pose) * cd_T_m_inv) for t in after])
    t_after = (after - t_switch) * 1e-9
    settled = settling(History(t_after, {"c_psi_err": err}), "c_psi_err")["all_s"]
    print(
        f"\n{case}: {len(limit)}/{len(before)} frames LIMIT, kappa max {kappa.max():.1f} (stop {STOP_KAPPA:g}), "
        f"scale at the end {scale[-1]:.3f}, |e_p| {e_before[-1] * 1e3:.0f} mm, max |q̇| in the last "
        f"{REST_CHECK_S} s {np.abs(qd[rest_window]).max():.4f} rad/s; min margin to a joint limit "
        f"{np.min(np.minimum(q - kin.lower, kin.upper - q)):.3f} rad; back in reach: settled after {settled} s, "
        f"final |dr| {np.linalg.norm(err[-1, :3]) * 1e3:.2f} mm"
    )
    assert settled is not None and settled <= RECOVER_WITHIN_S, f"not settled {RECOVER_WITHIN_S} s after the switch"
    assert np.linalg.norm(err[-1, :3]) < 2e-3
    record_case(
        "workspace_faults",
        case,
        {
            "goal_c_psi_m": FAULTY_GOALS[case],
            "frames_before_switch": len(before),
            "frames_limit": len(limit),
            "kappa_max": float(kappa.max()),
            "singularity_stop": STOP_KAPPA,
            "velocity_scale_end": float(scale[-1]),
            "position_error_end_m": float(e_before[-1]),
            "rest_max_q_dot": float(np.abs(qd[rest_window]).max()),
            "min_joint_limit_margin_rad": float(np.min(np.minimum(q - kin.lower, kin.upper - q))),
            "settled_after_switch_s": float(settled),
            "final_position_error_m": float(np.linalg.norm(err[-1, :3])),
            "t_switch_s": t_switch * 1e-9,
        },
    )
