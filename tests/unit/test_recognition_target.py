"""Beyond the paper: the J_N term of Eq. (1) (``mff: hand_target``) and the target-motion Kalman filter.

J_N is checked against a numerical derivative of ᶜψ_M = se3_to_psi(ʷT_C⁻¹ ʷT_M(t)) along a random target
twist; a population shifted with J_N ʷφ̇_M Δt follows a target moving at constant velocity while the hand
is still; the filter recovers a known twist from noisy poses, gives nothing before it has converged, and
resets when the target is lost.
"""

import numpy as np
import pinocchio as pin
import pytest

from vs_interfaces.kinematics import Q_E0, ArmKinematics
from vs_interfaces.se3 import psi_to_se3, se3_to_psi
from vs_recognition.mff import Motion, j_n, shift, target_psi_rate
from vs_recognition.target_motion import TargetMotionConfig, TargetMotionFilter, world_marker


@pytest.fixture(scope="module")
def kin():
    return ArmKinematics()


def moved(w_T_m: pin.SE3, twist: np.ndarray, t: float) -> pin.SE3:
    """ʷT_M(t) for a constant twist [ʷṙ_M; ʷω_M] (origin velocity and world angular velocity)."""
    return pin.SE3(pin.exp3(twist[3:] * t) @ w_T_m.rotation, w_T_m.translation + twist[:3] * t)


@pytest.mark.parametrize("seed", [1, 2, 3, 4, 5])
def test_jn_matches_the_numerical_derivative_along_a_random_target_twist(kin, seed):
    rng = np.random.default_rng(seed)
    q = Q_E0 + rng.uniform(-0.4, 0.4, 7)
    w_T_c = kin.w_T_c(q)
    c_T_m = psi_to_se3(
        [rng.uniform(-0.15, 0.15), rng.uniform(-0.1, 0.1), rng.uniform(0.8, 1.4), *rng.uniform(-0.3, 0.3, 3)]
    )
    w_T_m = w_T_c * c_T_m
    twist = np.concatenate([rng.normal(0, 0.1, 3), rng.normal(0, 0.5, 3)])
    h = 1e-6
    numeric = (
        se3_to_psi(w_T_c.inverse() * moved(w_T_m, twist, h)) - se3_to_psi(w_T_c.inverse() * moved(w_T_m, twist, -h))
    ) / (2 * h)
    psi = se3_to_psi(c_T_m)[None]
    analytic = j_n(w_T_c.rotation, psi)[0] @ twist  # Eq. (1), J_N ʷφ̇_M
    np.testing.assert_allclose(analytic, numeric, atol=1e-7)
    np.testing.assert_allclose(target_psi_rate(psi, w_T_c.rotation, twist)[0], analytic, atol=1e-12)


def test_population_moves_with_a_constant_velocity_target_while_the_hand_is_still(kin):
    rng = np.random.default_rng(7)
    q = Q_E0.copy()
    w_T_c = kin.w_T_c(q)
    w_T_m0 = w_T_c * psi_to_se3([0.02, 0.05, 1.1, 0.05, -0.1, 0.03])
    twist = np.array([0.03, -0.02, 0.05, 0.0, 0.0, 0.2])  # 6 cm/s and 11 °/s
    # a population around the true pose; the hand still: q̇ = 0
    pop = se3_to_psi(w_T_c.inverse() * w_T_m0)[None] + rng.normal(0, [0.003] * 3 + [0.003] * 3, (50, 6))
    dt = 1 / 30
    still = Motion(w_T_c.rotation, kin.w_J_c(q), np.zeros(7), dt)
    hand_only, with_target = pop.copy(), pop.copy()
    for k in range(30):  # one second
        hand_only = shift(hand_only, still)  # Eq. (3): nothing moves
        with_target = shift(with_target, still.with_target(twist))  # + J_N ʷφ̇_M Δt
    truth = se3_to_psi(w_T_c.inverse() * moved(w_T_m0, twist, 30 * dt))
    np.testing.assert_allclose(hand_only, pop, atol=1e-12)
    offset_before = pop.mean(axis=0) - se3_to_psi(w_T_c.inverse() * w_T_m0)
    offset_after = with_target.mean(axis=0) - truth
    # the population's centre moved by the target's motion (~ 6 cm) to within 1 mm / 1e-3 of its old offset
    assert np.linalg.norm(truth[:3] - se3_to_psi(w_T_c.inverse() * w_T_m0)[:3]) > 0.05
    np.testing.assert_allclose(offset_after, offset_before, atol=1e-3)
    # and its spread is kept (a rigid move, not a collapse or a blow-up)
    np.testing.assert_allclose(with_target.std(axis=0), pop.std(axis=0), rtol=0.05)


def noisy(T: pin.SE3, rng, sp=0.002, sr=0.005) -> pin.SE3:
    return pin.SE3(pin.exp3(rng.normal(0, sr, 3)) @ T.rotation, T.translation + rng.normal(0, sp, 3))


def test_filter_recovers_a_constant_twist_from_noisy_poses():
    rng = np.random.default_rng(3)
    f = TargetMotionFilter(TargetMotionConfig())
    w_T_m0 = pin.SE3(pin.exp3(np.array([0.1, -0.2, 0.3])), np.array([1.5, 0.1, 0.4]))
    twist = np.array([0.02, -0.01, 0.0, 0.0, 0.0, 0.05])
    dt = 1 / 30
    out = []
    for k in range(300):  # 10 s
        f.update(k * dt, noisy(moved(w_T_m0, twist, k * dt), rng))
        out.append(f.estimate())
    assert not out[0].converged and out[0].twist.shape == (6,)
    first = next(i for i, e in enumerate(out) if e.converged)
    assert 10 <= first < 90  # needs min_updates, converges within 3 s
    late = np.array([e.twist for e in out[150:]])
    err = np.abs(late.mean(axis=0) - twist)
    assert np.all(err[:3] < 2e-3) and np.all(err[3:] < 5e-3), err
    assert np.all(late[:, :3].std(axis=0) < 3e-3)  # velocity noise of a few mm/s from 2 mm pose noise
    cov = out[-1].covariance
    assert cov.shape == (6, 6) and np.allclose(cov, cov.T) and np.all(np.linalg.eigvalsh(cov) > 0)
    # the covariance is honest: the late errors are within 3 sigma of the filter's own std
    sd = np.sqrt(np.diag(cov))
    assert np.all(np.abs(late.mean(axis=0) - twist) < 3 * sd + 1e-3)


def test_filter_gives_nothing_until_converged_and_resets_on_loss():
    rng = np.random.default_rng(4)
    f = TargetMotionFilter()
    assert f.estimate() is None and f.converged_twist() is None
    T = pin.SE3(np.eye(3), np.array([1.5, 0.0, 0.4]))
    dt = 1 / 30
    for k in range(5):
        f.update(k * dt, noisy(T, rng))
        assert f.converged_twist() is None  # fewer than min_updates
    for k in range(5, 120):
        f.update(k * dt, noisy(T, rng))
    assert f.converged_twist() is not None
    # the target is lost for longer than max_gap: reset, nothing published until it converges again
    t = 120 * dt
    for k in range(10):
        f.miss(t + k * dt)
    assert f.resets == 1 and f.estimate() is None
    f.update(t + 10 * dt, noisy(T, rng))
    assert f.converged_twist() is None


def test_filter_gate_rejects_a_jump_and_restarts_when_it_persists():
    rng = np.random.default_rng(5)
    f = TargetMotionFilter()
    T = pin.SE3(np.eye(3), np.array([1.5, 0.0, 0.4]))
    dt = 1 / 30
    for k in range(90):
        f.update(k * dt, noisy(T, rng))
    v_before = f.converged_twist()
    far = pin.SE3(np.eye(3), np.array([1.5, 0.2, 0.4]))  # a GA jump 20 cm aside
    assert f.update(90 * dt, far) is False and f.rejected == 1
    np.testing.assert_allclose(f.converged_twist(), v_before, atol=1e-9)  # the state is untouched
    for k in range(91, 95):
        f.update(k * dt, far)
    assert f.resets == 1  # five rejections in a row: the filter restarts at the new pose
    assert np.allclose(f.pose().translation, far.translation)


def test_world_marker_is_hand_pose_times_estimate(kin):
    q = Q_E0 + 0.1
    c_T_m = psi_to_se3([0.01, 0.02, 1.0, 0.1, 0.0, 0.0])
    assert np.allclose(world_marker(kin.w_T_c(q), c_T_m).homogeneous, (kin.w_T_c(q) * c_T_m).homogeneous)


def test_config_is_validated():
    with pytest.raises(ValueError, match="q_linear"):
        TargetMotionConfig(q_linear=0.0).validate()


def test_no_output_while_the_estimates_jump_as_a_converging_ga_does():
    # a GA still converging: its estimates hop by a few centimetres per frame around a still marker
    rng = np.random.default_rng(6)
    f = TargetMotionFilter()
    T = pin.SE3(np.eye(3), np.array([1.5, 0.0, 0.4]))
    dt = 1 / 30
    for k in range(60):
        f.update(k * dt, noisy(T, rng, sp=0.03, sr=0.05))
        assert f.converged_twist() is None, k
    for k in range(60, 150):  # then it has found the marker: ordinary noise
        f.update(k * dt, noisy(T, rng))
    assert f.converged_twist() is not None and f.mean_nis < 18.0
