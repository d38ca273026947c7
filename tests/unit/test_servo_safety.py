"""vs_servo's safety layer: damped pseudo-inverse, singularity slow-down/stop, joint limits, null space."""

from __future__ import annotations

import numpy as np
from servo_setup import params

from vs_interfaces import se3
from vs_interfaces.paper import E1_GOAL_C_PSI_M, E1_START_C_PSI_M
from vs_servo import safety
from vs_servo.control import ServoController, StatusCode
from vs_servo.goals import ConstantGoal

RNG = np.random.default_rng(3)
E1_GOAL = list(E1_GOAL_C_PSI_M)
E1_START = list(E1_START_C_PSI_M)


def jacobian_with(svals) -> np.ndarray:
    U, _ = np.linalg.qr(RNG.normal(size=(6, 6)))
    V, _ = np.linalg.qr(RNG.normal(size=(7, 7)))
    return (U * np.asarray(svals, float)) @ V[:, :6].T


def test_damped_pinv_is_exact_when_well_conditioned_and_bounded_when_singular():
    J = jacobian_with([3, 2.5, 2, 1.5, 1.2, 1.0])
    Jp, s = safety.damped_pinv(J, 0.05, 0.05)
    assert np.allclose(Jp, np.linalg.pinv(J), atol=1e-12)
    J = jacobian_with([3, 2.5, 2, 1.5, 1.2, 1e-6])  # (nearly) singular
    Jp, s = safety.damped_pinv(J, 0.05, 0.05)
    assert np.isclose(safety.condition_number(s), 3e6, rtol=1e-3)
    # without damping the gain along the lost direction would be 1e6; damped it is σ/(σ²+λ²) <= 1/(2λ)
    assert np.linalg.norm(Jp, 2) <= 1.0 / (2 * 0.05) + 1e-9


def test_singularity_scale_slows_then_stops_only_towards_the_singularity():
    assert safety.singularity_scale(10.0, None, 17, 30) == (1.0, "")
    sc, why = safety.singularity_scale(23.5, None, 17, 30)
    assert np.isclose(sc, 0.5) and "slowing" in why
    sc, why = safety.singularity_scale(31.0, 32.0, 17, 30)
    assert sc == 0.0 and "stopped" in why
    sc, why = safety.singularity_scale(31.0, 30.5, 17, 30)  # moving away: allowed
    assert sc == 1.0 and "away" in why


def test_joint_velocity_scale_keeps_the_direction():
    q_dot = np.array([0.5, -2.0, 1.0, 0.0, 3.0, 0.1, -0.2])
    vmax = np.array([1.0, 1.0, 2.0, 2.0, 6.28, 6.28, 6.28])
    sc, why = safety.joint_velocity_scale(q_dot, vmax)
    assert np.isclose(sc, 0.5) and "S2" in why
    assert np.all(np.abs(q_dot * sc) <= vmax + 1e-12)
    assert safety.joint_velocity_scale(q_dot * 0.1, vmax) == (1.0, "")


def test_joint_position_scale_only_towards_the_limit():
    lo, hi = -np.ones(7), np.ones(7)
    q = np.array([0.95, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    sc, why = safety.joint_position_scale(q, np.array([1.0, 0, 0, 0, 0, 0, 0]), lo, hi, 0.1)
    assert np.isclose(sc, 0.5) and "upper" in why and "S1" in why
    assert safety.joint_position_scale(q, np.array([-1.0, 0, 0, 0, 0, 0, 0]), lo, hi, 0.1)[0] == 1.0
    q[0] = 1.0
    sc, why = safety.joint_position_scale(q, np.array([0.1, 0, 0, 0, 0, 0, 0]), lo, hi, 0.1)
    assert sc == 0.0 and "stopped" in why
    q = -np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.97])
    sc, why = safety.joint_position_scale(q, -np.ones(7), lo, hi, 0.1)
    assert np.isclose(sc, 0.3) and "W2" in why and "lower" in why


def test_twist_speed_scale():
    sc, why = safety.twist_speed_scale(np.array([0.6, 0, 0, 0, 0, 0.1]), 0.3, 0.8)
    assert np.isclose(sc, 0.5) and "m/s" in why
    sc, why = safety.twist_speed_scale(np.array([0.1, 0, 0, 0, 1.6, 0]), 0.3, 0.8)
    assert np.isclose(sc, 0.5) and "rad/s" in why


def test_null_space_avoidance_leaves_the_hand_twist_alone_and_pushes_back_from_limits():
    lo, hi = -np.full(7, 2.0), np.full(7, 2.0)
    q = np.array([0.0, 1.9, 0.0, -1.8, 0.0, 0.0, 0.0])  # S2 and E1 deep in the activation band
    q_dot_0 = safety.joint_limit_avoidance(q, lo, hi, 0.8, 1.0)
    assert q_dot_0[1] < 0 and q_dot_0[3] > 0 and np.count_nonzero(q_dot_0) == 2
    assert np.allclose(safety.joint_limit_avoidance(np.zeros(7), lo, hi, 0.8, 1.0), 0.0)
    J = jacobian_with([3, 2.5, 2, 1.5, 1.2, 1.0])
    p = params(null_space_gain=1.0, q_lower=lo, q_upper=hi)
    goal = ConstantGoal(E1_GOAL).sample(0.0)
    r = ServoController(p).step(se3.psi_to_se3(E1_START), 0.0, goal, q, np.eye(3), J)
    r0 = ServoController(params(q_lower=lo, q_upper=hi)).step(se3.psi_to_se3(E1_START), 0.0, goal, q, np.eye(3), J)
    assert np.allclose(J @ r.q_dot_d, J @ r0.q_dot_d, atol=1e-10)  # same hand twist
    assert not np.allclose(r.q_dot_d, r0.q_dot_d)  # but the joints differ ...
    d = r.q_dot_d - r0.q_dot_d
    assert d @ q_dot_0 > 0  # ... in the direction away from the limits


def test_controller_reports_limit_and_scales_the_whole_vector():
    J = jacobian_with([3, 2.5, 2, 1.5, 1.2, 1.0])
    goal = ConstantGoal(E1_GOAL).sample(0.0)
    free = ServoController(params()).step(se3.psi_to_se3(E1_START), 0.0, goal, np.zeros(7), np.eye(3), J)
    vmax = np.full(7, 0.5 * np.max(np.abs(free.q_dot_d)))
    r = ServoController(params(q_dot_max=vmax)).step(se3.psi_to_se3(E1_START), 0.0, goal, np.zeros(7), np.eye(3), J)
    assert r.status == StatusCode.LIMIT and "joint velocity limit" in r.message
    assert np.isclose(r.velocity_scale, 0.5)
    assert np.allclose(r.q_dot_d, 0.5 * free.q_dot_d)


def test_controller_stops_towards_a_singularity_but_lets_the_arm_leave_it():
    goal = ConstantGoal(E1_GOAL).sample(0.0)
    J_sing = jacobian_with([3, 2.5, 2, 1.5, 1.2, 0.05])  # κ = 60 > 30
    J_worse = jacobian_with([3, 2.5, 2, 1.5, 1.2, 0.04])  # κ = 75 a step ahead: towards the singularity
    towards = ServoController(params(), jacobian_fn=lambda q: J_worse)
    r = towards.step(se3.psi_to_se3(E1_START), 0.0, goal, np.zeros(7), np.eye(3), J_sing)
    assert r.status == StatusCode.LIMIT and "singularity" in r.message
    assert np.array_equal(r.q_dot_d, np.zeros(7)) and r.condition_number > 30
    J_better = jacobian_with([3, 2.5, 2, 1.5, 1.2, 1.0])
    away = ServoController(params(), jacobian_fn=lambda q: J_better)
    r = away.step(se3.psi_to_se3(E1_START), 0.0, goal, np.zeros(7), np.eye(3), J_sing)
    assert r.status == StatusCode.TRACKING and np.linalg.norm(r.q_dot_d) > 0
