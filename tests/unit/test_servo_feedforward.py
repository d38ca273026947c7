"""Beyond the paper: the servo's feed-forward (``feedforward: none | goal | goal_target``), the time
derivative of Eq. (4) ʷT_Cd(t) = ʷT_M(t) ᶜᵈT_M(t)⁻¹ added to Eq. (10)-(11) before the pseudo-inverse.

Signs and frames of each term against a numerical derivative of ʷT_Cd(t); ``none`` is the paper's law
bit for bit; the speed limit still bounds the total twist; in the kinematic loop E2 at T = 20 s with
``feedforward: goal`` has an x RMS below a third of ``none``, and a turning E3 target with the true twist
(``goal_target``) is followed more closely than with ``goal``.
"""

import numpy as np
import pinocchio as pin
import pytest
from servo_setup import controller

from vs_analysis.kinematic_loop import KinematicLoop, world_marker_for
from vs_interfaces import se3
from vs_interfaces.contract import R_T_M
from vs_servo import settings
from vs_servo.control import ServoParams, goal_feedforward, target_feedforward
from vs_servo.goals import ConstantGoal, GoalSample, SinusoidGoal


def twist_of(T_of_t, t: float, h: float = 1e-6) -> np.ndarray:
    """[ṗ; ω] (Σ_W, ω from S(ω) = Ṙ Rᵀ) of a pose trajectory by central differences."""
    a, b, m = T_of_t(t - h), T_of_t(t + h), T_of_t(t)
    p_dot = (b.translation - a.translation) / (2 * h)
    R_dot = (b.rotation - a.rotation) / (2 * h)
    S = R_dot @ m.rotation.T
    return np.concatenate([p_dot, pin.unSkew(0.5 * (S - S.T))])


def test_goal_term_is_the_rate_of_the_desired_hand_pose_eq4(kin):
    rng = np.random.default_rng(1)
    w_T_c = kin.w_T_c(kin.q_e0)
    c_T_m = se3.psi_to_se3([0.03, 0.07, 1.2, 0.1, -0.05, 0.08])
    w_T_m = w_T_c * c_T_m  # the target is still
    # a goal that translates and turns: ᶜᵈT_M(t) = exp(t ξ) ᶜᵈT_M(0)
    xi = np.concatenate([rng.normal(0, 0.05, 3), rng.normal(0, 0.2, 3)])
    cd_T_m0 = se3.psi_to_se3([0.0, 0.07, 1.3, 0.02, 0.0, -0.03])

    def cd_T_m(t):
        return pin.exp6(pin.Motion(xi * t)) * cd_T_m0

    H_dot = (cd_T_m(1e-6).homogeneous - cd_T_m(-1e-6).homogeneous) / 2e-6
    ff = goal_feedforward(c_T_m, GoalSample(cd_T_m(0.0), H_dot), w_T_c.rotation)
    numeric = twist_of(lambda t: w_T_m * cd_T_m(t).inverse(), 0.0)  # d/dt of Eq. (4)
    np.testing.assert_allclose(ff, numeric, atol=1e-6)


def test_e2_goal_term_moves_the_hand_against_the_goals_x(kin):
    # Eq. (19): the marker should appear further along +x_Cd, so the camera moves along -x_C
    w_T_c = kin.w_T_c(kin.q_e0)
    g = SinusoidGoal(0.1, 20.0, 0.07, 1.3).sample(0.5)
    c_T_m = g.cd_T_m  # on the goal
    ff = goal_feedforward(c_T_m, g, w_T_c.rotation)
    x_dot = 0.1 * 2 * np.pi / 20 * np.cos(2 * np.pi * 0.5 / 20)
    np.testing.assert_allclose(w_T_c.rotation.T @ ff[:3], [-x_dot, 0, 0], atol=1e-12)  # in Σ_C
    np.testing.assert_allclose(ff[3:], 0, atol=1e-12)


def test_target_term_is_the_rate_of_the_desired_hand_pose_eq4(kin):
    rng = np.random.default_rng(2)
    w_T_c = kin.w_T_c(kin.q_e0)
    c_T_m = se3.psi_to_se3([0.03, 0.07, 1.0, 0.1, -0.05, 0.08])
    w_T_m0 = w_T_c * c_T_m
    tw = np.concatenate([rng.normal(0, 0.05, 3), rng.normal(0, 0.3, 3)])  # ʷṙ_M (origin), ʷω_M
    cd_T_m = se3.psi_to_se3([0.0, 0.01, 0.9, 0.0, 0.0, 0.0])

    def w_T_m(t):
        return pin.SE3(pin.exp3(tw[3:] * t) @ w_T_m0.rotation, w_T_m0.translation + tw[:3] * t)

    ff = target_feedforward(c_T_m, GoalSample(cd_T_m), w_T_c.rotation, tw)
    numeric = twist_of(lambda t: w_T_m(t) * cd_T_m.inverse(), 0.0)  # d/dt of Eq. (4)
    np.testing.assert_allclose(ff, numeric, atol=1e-6)
    # pure rotation of the target: the goal camera 0.9 m in front swings round, ṙ_Cd = ω × (r_Cd - r_M)
    ff_rot = target_feedforward(c_T_m, GoalSample(cd_T_m), w_T_c.rotation, np.r_[0, 0, 0, 0, 0, 0.1])
    w_r_m_cd = (w_T_m0 * cd_T_m.inverse()).translation - w_T_m0.translation
    np.testing.assert_allclose(ff_rot[:3], np.cross([0, 0, 0.1], w_r_m_cd), atol=1e-12)


def test_modes_none_goal_goal_target_in_one_step(kin):
    q = kin.q_e0
    w_T_c = kin.w_T_c(q)
    J = kin.w_J_c(q)
    g = SinusoidGoal(0.1, 20.0, 0.07, 1.3).sample(2.0)
    c_T_m = se3.psi_to_se3([0.01, 0.07, 1.3, 0.0, 0.0, 0.0])
    tw = np.array([0.01, 0.0, 0.0, 0.0, 0.0, 0.02])
    r = {
        m: controller(kin, feedforward=m).step(c_T_m, 2.0, g, q, w_T_c.rotation, J, target_twist=tw)
        for m in ("none", "goal", "goal_target")
    }
    paper = controller(kin).step(c_T_m, 2.0, g, q, w_T_c.rotation, J)
    np.testing.assert_array_equal(r["none"].q_dot_d, paper.q_dot_d)  # none = the paper's law, bit for bit
    assert np.all(r["none"].w_twist_ff == 0) and not r["none"].target_twist_used
    np.testing.assert_allclose(
        r["goal"].w_twist_d - r["none"].w_twist_d, goal_feedforward(c_T_m, g, w_T_c.rotation), atol=1e-12
    )
    assert r["goal_target"].target_twist_used
    np.testing.assert_allclose(
        r["goal_target"].w_twist_d - r["goal"].w_twist_d, target_feedforward(c_T_m, g, w_T_c.rotation, tw), atol=1e-12
    )
    # without a converged twist, goal_target is goal
    no_tw = controller(kin, feedforward="goal_target").step(c_T_m, 2.0, g, q, w_T_c.rotation, J)
    np.testing.assert_allclose(no_tw.q_dot_d, r["goal"].q_dot_d, atol=1e-12)
    assert not no_tw.target_twist_used


def test_feedforward_stays_inside_the_speed_limit(kin):
    q = kin.q_e0
    w_T_c = kin.w_T_c(q)
    g = GoalSample(se3.psi_to_se3([0.0, 0.01, 0.9, 0, 0, 0]))
    c = controller(kin, feedforward="goal_target", max_linear_speed=0.05)
    r = c.step(g.cd_T_m, 0.0, g, q, w_T_c.rotation, kin.w_J_c(q), target_twist=np.r_[0.5, 0, 0, 0, 0, 0])
    assert np.linalg.norm(r.w_twist_d[:3]) <= 0.05 + 1e-12 and r.velocity_scale < 1.0
    assert r.status.name == "LIMIT"


def test_non_finite_target_twist_stops(kin):
    q = kin.q_e0
    w_T_c = kin.w_T_c(q)
    g = GoalSample(se3.psi_to_se3([0.0, 0.01, 0.9, 0, 0, 0]))
    r = controller(kin, feedforward="goal_target").step(
        g.cd_T_m, 0.0, g, q, w_T_c.rotation, kin.w_J_c(q), target_twist=np.r_[np.nan, 0, 0, 0, 0, 0]
    )
    assert r.status.name == "STOPPED" and np.all(r.q_dot_d == 0)


def test_unknown_feedforward_mode_is_refused_naming_it(kin):
    with pytest.raises(ValueError, match="feedforward"):
        settings.build({"feedforward": "psychic"})
    with pytest.raises(ValueError, match="feedforward = 'psychic' must be one of"):
        ServoParams(q_lower=kin.lower, q_upper=kin.upper, q_dot_max=kin.velocity_limits, feedforward="psychic")


def e2_rms(kin, mode: str, period: float = 20.0) -> np.ndarray:
    q0 = kin.q_e0
    w_T_m = world_marker_for(kin, q0, [0.0, 0.070, 1.300, 0.0, 0.0, 0.0])
    loop = KinematicLoop(
        controller(kin, feedforward=mode), kin, q0=q0, w_T_m=w_T_m, goal=SinusoidGoal(0.1, period, 0.070, 1.300)
    )
    h = loop.run(period)
    return np.sqrt(np.mean(h.e0_dpsi**2, axis=0))


def test_e2_at_20_s_goal_feedforward_cuts_the_x_rms_below_a_third(kin):
    none, goal = e2_rms(kin, "none"), e2_rms(kin, "goal")
    assert none[0] > 0.01  # the P law's lag: ~ 18 mm
    assert goal[0] < none[0] / 3.0, (none[0], goal[0])
    assert np.all(goal[1:3] < 1e-3) and np.all(goal[3:] < 1e-3)


def test_e3_turning_target_with_its_true_twist_is_followed_closer(kin):
    # evaluation of the servo term alone (the recogniser's estimate is tested in the graph benchmark)
    def w_T_m(t):
        th = np.radians(8.0) * np.sin(2 * np.pi * max(t - 2.0, 0.0) / 40.0)
        return pin.SE3(pin.exp3(np.array([0.0, 0.0, th])), np.array([1.518, 0.0, 0.0])) * pin.SE3(R_T_M)

    def true_twist(t):
        tw = twist_of(w_T_m, t, 1e-5)
        return np.concatenate([tw[:3], tw[3:]])

    q0 = kin.solve_ik(w_T_m(0.0) * ConstantGoal([0.0, 0.010, 0.900, 0, 0, 0]).cd_T_m.inverse(), kin.q_e0)
    rms = {}
    for mode, tw in (("goal", None), ("goal_target", true_twist)):
        loop = KinematicLoop(
            controller(kin, feedforward=mode),
            kin,
            q0=q0,
            w_T_m=w_T_m,
            goal=ConstantGoal([0.0, 0.010, 0.900, 0, 0, 0]),
            target_twist=tw,
        )
        h = loop.run(22.0)
        rms[mode] = np.sqrt(np.mean(h.c_psi_err[h.t > 2.0, :3] ** 2, axis=0))
    assert np.linalg.norm(rms["goal"]) > 1e-3  # the turn is felt
    assert np.linalg.norm(rms["goal_target"]) < 0.3 * np.linalg.norm(rms["goal"]), rms
