"""vs_servo's control law (Eq. 6-12): each equation's sign and frame against a numerical derivative or a
hand-made case, and the controller's states (zero at the goal, lost target, NaN)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from servo_setup import params

from vs_interfaces import se3
from vs_interfaces.contract import N_JOINTS
from vs_interfaces.paper import E1_GOAL_C_PSI_M, E1_START_C_PSI_M
from vs_servo import control
from vs_servo.control import ServoController, StatusCode
from vs_servo.goals import ConstantGoal, GoalSample

RNG = np.random.default_rng(7)
E1_GOAL = list(E1_GOAL_C_PSI_M)


def random_se3(scale=0.3) -> pin.SE3:
    return pin.exp6(pin.Motion(RNG.normal(size=6) * scale))


def se3_at(T0: pin.SE3, xi: np.ndarray, t: float) -> pin.SE3:
    """T(t) = exp(t ξ) T0 (a smooth trajectory)."""
    return pin.exp6(pin.Motion(xi * t)) * T0


def full_rank_jacobian(kappa: float = 3.0) -> np.ndarray:
    """A random 6x7 Jacobian with singular values from 1 to ``kappa``."""
    U, _ = np.linalg.qr(RNG.normal(size=(6, 6)))
    V, _ = np.linalg.qr(RNG.normal(size=(7, 7)))
    return (U * np.linspace(kappa, 1.0, 6)) @ V[:, :6].T


# --- Eq. (6) ------------------------------------------------------------------------------------------


def test_pose_error_is_identity_at_the_goal():
    cd_T_m = se3.psi_to_se3(E1_GOAL)
    e = control.pose_error(cd_T_m, cd_T_m)
    assert np.allclose(e.homogeneous, np.eye(4), atol=1e-12)


def test_pose_error_hand_made_translation():
    # The marker is seen 0.1 m further right (+x_C) than desired: the desired camera frame is 0.1 m to the
    # right of the camera, so the camera must move along +x_C.
    cd_T_m = pin.SE3(np.eye(3), np.array([0.0, 0.0, 0.9]))
    c_T_m = pin.SE3(np.eye(3), np.array([0.1, 0.0, 0.9]))
    e = control.pose_error(c_T_m, cd_T_m)
    assert np.allclose(e.translation, [0.1, 0.0, 0.0])
    assert np.allclose(e.rotation, np.eye(3))


def test_pose_error_equals_world_form_of_eq_4_5():
    # Eq. (6) = ʷT_C⁻¹ ʷT_Cd with ʷT_Cd = ʷT_M ᶜᵈT_M⁻¹ (Eq. 4) and ʷT_C = ʷT_M ᶜT_M⁻¹ (Eq. 5).
    for _ in range(20):
        w_T_m, c_T_m, cd_T_m = random_se3(1.0), random_se3(1.0), random_se3(1.0)
        w_T_cd = w_T_m * cd_T_m.inverse()
        w_T_c = w_T_m * c_T_m.inverse()
        assert np.allclose(
            control.pose_error(c_T_m, cd_T_m).homogeneous, (w_T_c.inverse() * w_T_cd).homogeneous, atol=1e-12
        )


# --- Eq. (7)-(9) -------------------------------------------------------------------------------------


def test_pose_error_rate_matches_numerical_derivative():
    c_T_m0, cd_T_m0 = random_se3(), random_se3()
    xi_m, xi_d = RNG.normal(size=6) * 0.5, RNG.normal(size=6) * 0.5
    t, h = 0.3, 1e-6
    c_T_m = lambda s: se3_at(c_T_m0, xi_m, s)  # noqa: E731
    cd_T_m = lambda s: se3_at(cd_T_m0, xi_d, s)  # noqa: E731
    cd_dot = (cd_T_m(t + h).homogeneous - cd_T_m(t - h).homogeneous) / (2 * h)  # the goal's rate, given
    got = control.pose_error_rate(c_T_m(t), c_T_m(t - h), h, cd_T_m(t), cd_dot)
    numeric = (
        control.pose_error(c_T_m(t + h), cd_T_m(t + h)).homogeneous
        - control.pose_error(c_T_m(t - h), cd_T_m(t - h)).homogeneous
    ) / (2 * h)
    assert np.allclose(got, numeric, atol=1e-5)


def test_angular_velocity_error_of_a_known_rotation_rate():
    # R(t) = exp(S(ω) t) R0  =>  Ṙ Rᵀ = S(ω)
    w = np.array([0.3, -0.2, 0.5])
    R0 = pin.exp3(np.array([0.4, 0.1, -0.7]))
    t, h = 0.2, 1e-6
    R = lambda s: pin.exp3(w * s) @ R0  # noqa: E731
    R_dot = (R(t + h) - R(t - h)) / (2 * h)
    assert np.allclose(control.angular_velocity_error(R(t), R_dot), w, atol=1e-7)


def test_quaternion_error_hand_made():
    th = 0.3
    T = pin.SE3(pin.exp3(np.array([0.0, 0.0, th])), np.zeros(3))
    assert np.allclose(control.quaternion_error(T), [0.0, 0.0, np.sin(th / 2)])
    T = pin.SE3(pin.exp3(np.array([-th, 0.0, 0.0])), np.zeros(3))
    assert np.allclose(control.quaternion_error(T), [-np.sin(th / 2), 0.0, 0.0])


def _camera_moved(w_T_c: pin.SE3, w_twist: np.ndarray, dt: float) -> pin.SE3:
    """Move a free camera by a twist [ʷv of its origin; ʷω] for dt (what Pinocchio's LOCAL_WORLD_ALIGNED
    Jacobian rows mean)."""
    R = pin.exp3(w_twist[3:] * dt) @ w_T_c.rotation
    return pin.SE3(R, w_T_c.translation + w_twist[:3] * dt)


def test_rate_terms_oppose_the_camera_motion():
    # A still target, a constant goal, a camera moving with twist V: the error rate of Eq. (7)-(9) is −V
    # (seen in Σ_C, at the camera origin), so positive K_Vp, K_Vo damp the motion.
    w_T_m = pin.SE3(pin.exp3(np.array([0.1, 0.2, 0.3])), np.array([1.2, 0.1, 0.5]))
    w_T_c = pin.SE3(pin.exp3(np.array([-1.2, 0.9, -0.3])), np.array([0.2, 0.0, 0.6]))
    cd_T_m = se3.psi_to_se3(E1_GOAL)
    V = np.array([0.05, -0.02, 0.03, 0.0, 0.0, 0.0])  # translation only: exact
    h = 1e-6
    c_T_m = lambda T: T.inverse() * w_T_m  # noqa: E731
    c0, c1 = c_T_m(w_T_c), c_T_m(_camera_moved(w_T_c, V, h))
    rate = control.pose_error_rate(c1, c0, h, cd_T_m, np.zeros((4, 4)))
    assert np.allclose(w_T_c.rotation @ rate[:3, 3], -V[:3], atol=1e-6)
    # rotation: ᶜω_{C,Cd} = −ᶜω_C
    V = np.array([0.0, 0.0, 0.0, 0.1, 0.3, -0.2])
    c1 = c_T_m(_camera_moved(w_T_c, V, h))
    e1 = control.pose_error(c1, cd_T_m)
    rate = control.pose_error_rate(c1, c0, h, cd_T_m, np.zeros((4, 4)))
    w_omega_err = w_T_c.rotation @ control.angular_velocity_error(e1.rotation, rate[:3, :3])
    assert np.allclose(w_omega_err, -V[3:], atol=1e-5)


# --- Eq. (10)-(11): the P terms drive the error to zero along straight lines -------------------------


def test_position_law_moves_the_camera_towards_the_desired_frame():
    # Pure translation error: ʷṙ_d = K_Pp ʷR_C ᶜr_{C,Cd} points from the camera to Σ_Cd in Σ_W.
    p = params(k_pp=1.5, k_po=0.0)
    w_T_m = pin.SE3(pin.exp3(np.array([0.3, -0.5, 0.2])), np.array([1.0, 0.2, 0.4]))
    cd_T_m = se3.psi_to_se3(E1_GOAL)
    w_T_cd = w_T_m * cd_T_m.inverse()
    w_T_c = pin.SE3(w_T_cd.rotation, w_T_cd.translation + np.array([-0.05, 0.1, 0.02]))
    c_T_cd = control.pose_error(w_T_c.inverse() * w_T_m, cd_T_m)
    twist = control.pd_twist(
        c_T_cd.translation, np.zeros(3), control.quaternion_error(c_T_cd), np.zeros(3), w_T_c.rotation, p
    )
    assert np.allclose(twist[:3], 1.5 * (w_T_cd.translation - w_T_c.translation))
    assert np.allclose(twist[3:], 0.0)


def test_orientation_law_reduces_the_quaternion_error_at_the_predicted_rate():
    # Pure rotation error: ω = K_Po ʷR_C ᶜΔε gives ε̇ = −½ η K_Po ε (unit-quaternion kinematics).
    p = params(k_pp=0.0, k_po=2.0)
    w_T_m = pin.SE3(pin.exp3(np.array([0.3, -0.5, 0.2])), np.array([1.0, 0.2, 0.4]))
    cd_T_m = se3.psi_to_se3(E1_GOAL)
    w_T_cd = w_T_m * cd_T_m.inverse()
    w_T_c = pin.SE3(w_T_cd.rotation @ pin.exp3(np.array([0.2, -0.3, 0.1])), w_T_cd.translation)
    err = lambda T: control.pose_error(T.inverse() * w_T_m, cd_T_m)  # noqa: E731
    e0 = err(w_T_c)
    eps0 = control.quaternion_error(e0)
    twist = control.pd_twist(np.zeros(3), np.zeros(3), eps0, np.zeros(3), w_T_c.rotation, p)
    h = 1e-6
    eps1 = control.quaternion_error(err(_camera_moved(w_T_c, twist, h)))
    eta0 = np.sqrt(1 - eps0 @ eps0)
    assert np.allclose((eps1 - eps0) / h, -0.5 * eta0 * 2.0 * eps0, atol=1e-5)


def test_eq_12_realises_the_twist():
    J = full_rank_jacobian()
    twist = RNG.normal(size=6)
    q_dot, J_pinv, s = control.joint_velocity(J, twist, damping=0.05, damping_sigma=0.05)
    assert s[-1] > 0.05  # far from singular: plain J⁺ = Jᵀ(JJᵀ)⁻¹
    assert np.allclose(J @ q_dot, twist, atol=1e-10)
    assert np.allclose(J_pinv, J.T @ np.linalg.inv(J @ J.T), atol=1e-10)


# --- the controller ----------------------------------------------------------------------------------


def _inputs(c_psi_m):
    J = full_rank_jacobian()
    return se3.psi_to_se3(c_psi_m), np.zeros(7), np.eye(3), J


def test_zero_error_gives_zero_command():
    ctrl = ServoController(params(k_vp=0.5, k_vo=0.5))
    goal = ConstantGoal(E1_GOAL).sample(0.0)
    c_T_m, q, R, J = _inputs(E1_GOAL)
    for k in range(3):
        r = ctrl.step(c_T_m, k / 30, goal, q, R, J)
        assert r.status == StatusCode.TRACKING, r.message
        assert np.allclose(r.q_dot_d, 0.0, atol=1e-12)
        assert np.allclose(r.position_error, 0.0) and np.allclose(r.orientation_error, 0.0)
        assert r.velocity_scale == 1.0


def test_first_step_has_no_rate_term_and_rate_is_a_finite_difference():
    p = params(k_pp=0.0, k_po=0.0, k_vp=1.0, k_vo=0.0, rate_filter_tau=0.0)
    ctrl = ServoController(p)
    goal = ConstantGoal(E1_GOAL).sample(0.0)
    c_T_m, q, R, J = _inputs([0.0, 0.010, 0.900, 0, 0, 0])
    assert np.allclose(ctrl.step(c_T_m, 0.0, goal, q, R, J).w_twist_d, 0.0)
    c_T_m2 = se3.psi_to_se3([0.003, 0.010, 0.900, 0, 0, 0])  # marker seen moving +x at 0.09 m/s
    r = ctrl.step(c_T_m2, 1 / 30, goal, q, R, J)
    assert np.allclose(r.w_twist_d, [0.09, 0, 0, 0, 0, 0], atol=1e-9)


def test_rate_low_pass_is_first_order():
    tau, dt = 0.1, 1 / 30
    ctrl = ServoController(params(k_pp=0.0, k_po=0.0, k_vp=1.0, rate_filter_tau=tau))
    goal = ConstantGoal(E1_GOAL).sample(0.0)
    _, q, R, J = _inputs(E1_GOAL)
    out = []
    for k in range(4):  # the marker drifts at a constant 0.09 m/s in x_C
        out.append(ctrl.step(se3.psi_to_se3([0.003 * k, 0.01, 0.9, 0, 0, 0]), k * dt, goal, q, R, J).w_twist_d[0])
    a = dt / (tau + dt)
    expect = [0.0, a * 0.09, (a + (1 - a) * a) * 0.09]
    assert np.allclose(out[:3], expect, atol=1e-9)


@pytest.mark.parametrize(
    "kw, needle",
    [
        (dict(valid=False), "invalid"),
        (dict(fitness=0.3), "fitness"),
        (dict(now_s=1.0), "old"),
    ],
)
def test_lost_target_holds_still_and_recovers(kw, needle):
    ctrl = ServoController(params(estimate_timeout=0.2, fitness_threshold=0.5, k_vp=1.0))
    goal = ConstantGoal(E1_GOAL).sample(0.0)
    c_T_m, q, R, J = _inputs(E1_START_C_PSI_M)
    assert ctrl.step(c_T_m, 0.0, goal, q, R, J).status == StatusCode.TRACKING
    r = ctrl.step(c_T_m, 0.5, goal, q, R, J, **kw)
    assert r.status == StatusCode.HOLDING_LOST_TARGET and needle in r.message
    assert np.array_equal(r.q_dot_d, np.zeros(7))
    assert np.linalg.norm(r.position_error) > 0.05  # the (untrusted) measured error is still reported
    # a valid estimate returns: tracking again, and no rate across the gap
    c_T_m2 = se3.psi_to_se3([-0.06, 0.07, 1.0, 0.1, -0.2, 0.12])
    r = ctrl.step(c_T_m2, 0.6, goal, q, R, J, fitness=0.9, now_s=0.6)
    assert r.status == StatusCode.TRACKING
    fresh = ServoController(ctrl.params).step(c_T_m2, 0.6, goal, q, R, J)
    assert np.allclose(r.q_dot_d, fresh.q_dot_d)


def test_nan_anywhere_stops():
    goal = ConstantGoal(E1_GOAL).sample(0.0)
    c_T_m, q, R, J = _inputs(E1_START_C_PSI_M)
    bad_T = pin.SE3(np.eye(3), np.array([np.nan, 0.0, 1.0]))
    cases = {
        "c_T_m": (bad_T, 0.0, goal, q, R, J),
        "q": (c_T_m, 0.0, goal, np.array([0, 0, np.nan, 0, 0, 0, 0.0]), R, J),
        "w_J_c": (c_T_m, 0.0, goal, q, R, np.full((6, 7), np.inf)),
        "w_R_c": (c_T_m, 0.0, goal, q, np.full((3, 3), np.nan), J),
        "cd_T_m_dot": (c_T_m, 0.0, GoalSample(goal.cd_T_m, np.full((4, 4), np.nan)), q, R, J),
        "stamp": (c_T_m, float("nan"), goal, q, R, J),
    }
    for name, args in cases.items():
        ctrl = ServoController(params())
        r = ctrl.step(*args)
        assert r.status == StatusCode.STOPPED, name
        assert name in r.message
        assert np.array_equal(r.q_dot_d, np.zeros(7))
    r = ServoController(params()).step(c_T_m, 0.0, goal, q, R, np.zeros((6, 6)))
    assert r.status == StatusCode.STOPPED and "shape" in r.message


def test_waiting_without_goal():
    c_T_m, q, R, J = _inputs(E1_GOAL)
    r = ServoController(params()).step(c_T_m, 0.0, None, q, R, J)
    assert r.status == StatusCode.WAITING and np.array_equal(r.q_dot_d, np.zeros(7))


def test_status_codes_mirror_the_message():
    from vs_interfaces.msg import ServoStatus

    for code in StatusCode:
        assert getattr(ServoStatus, code.name) == code.value


@pytest.mark.parametrize("kw", [dict(valid=False), dict(fitness=0.3), dict(valid=False, fitness=0.1)])
def test_on_invalid_use_servoes_on_an_invalid_estimate_like_the_paper(kw):
    """on_invalid = "use": the estimate is used as if it were valid (the same q_dot_d); a stale one still holds."""
    goal = ConstantGoal(E1_GOAL).sample(0.0)
    c_T_m, q, R, J = _inputs(E1_START_C_PSI_M)
    use = ServoController(params(on_invalid="use", fitness_threshold=0.5))
    r = use.step(c_T_m, 0.0, goal, q, R, J, **kw)
    ref = ServoController(params()).step(c_T_m, 0.0, goal, q, R, J)
    assert r.status == StatusCode.TRACKING and np.linalg.norm(r.q_dot_d) > 0
    assert np.allclose(r.q_dot_d, ref.q_dot_d)
    held = ServoController(params(fitness_threshold=0.5)).step(c_T_m, 0.0, goal, q, R, J, **kw)
    assert held.status == StatusCode.HOLDING_LOST_TARGET
    stale = use.step(c_T_m, 0.1, goal, q, R, J, now_s=1.0, **kw)
    assert stale.status == StatusCode.HOLDING_LOST_TARGET and "old" in stale.message


def test_wait_for_valid_holds_until_the_first_valid_estimate_then_uses_every_one():
    """wait_for_valid with on_invalid = "use" (the paper preset): WAITING with q_dot_d = 0 on invalid or
    low-fitness estimates before the first valid one; from it on every estimate is servoed on, invalid ones too."""
    goal = ConstantGoal(E1_GOAL).sample(0.0)
    c_T_m, q, R, J = _inputs(E1_START_C_PSI_M)
    ctrl = ServoController(params(on_invalid="use", wait_for_valid=True, fitness_threshold=0.5))
    for valid, fitness in ((False, 0.9), (True, 0.3)):
        r = ctrl.step(c_T_m, 0.0, goal, q, R, J, valid=valid, fitness=fitness)
        assert r.status == StatusCode.WAITING and not np.any(r.q_dot_d) and "wait_for_valid" in r.message
    assert ctrl.step(c_T_m, 0.0, goal, q, R, J, valid=True, fitness=0.8).status == StatusCode.TRACKING
    after = ctrl.step(c_T_m, 0.0, goal, q, R, J, valid=False, fitness=0.1)
    assert after.status == StatusCode.TRACKING and np.linalg.norm(after.q_dot_d) > 0
    assert ServoController(params()).found  # off by default: nothing to wait for


def test_params_are_validated():
    with pytest.raises(ValueError, match="on_invalid"):
        params(on_invalid="ignore")
    with pytest.raises(ValueError, match="k_pp"):
        params(k_pp=-1.0)
    with pytest.raises(ValueError, match="singularity"):
        params(singularity_slowdown=30.0, singularity_stop=17.0)
    with pytest.raises(ValueError, match="q_dot_max"):
        params(q_dot_max=np.zeros(6))
    with pytest.raises(ValueError, match="lower < upper"):
        params(q_lower=np.ones(7), q_upper=np.zeros(7))
    assert N_JOINTS == 7
