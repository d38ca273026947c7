"""Beyond the paper: the J_N term of Eq. (1) (``mff: hand_target``) and the target-motion Kalman filter.

J_N is checked against a numerical derivative of ᶜψ_M = se3_to_psi(ʷT_C⁻¹ ʷT_M(t)) along a random target
twist; a population shifted with J_N ʷφ̇_M Δt follows a target moving at constant velocity while the hand
is still; the filter recovers a known twist from noisy poses, gives nothing before it has converged, and
resets when the target is lost.
"""

import numpy as np
import pinocchio as pin
import pytest

from vs_interfaces.kinematics import Q_E0
from vs_interfaces.se3 import psi_to_se3, se3_to_psi
from vs_recognition.mff import Motion, j_n, shift, target_psi_rate
from vs_recognition.target_motion import TargetMotionConfig, TargetMotionFilter, shrink_twist, world_marker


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


def noisy(T: pin.SE3, rng, sp=0.001, sr=0.0025) -> pin.SE3:
    """White noise of the size of the recogniser's measured ʷT̂_M scatter (the filter's sigma defaults)."""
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
    assert 9 <= first < 90  # needs min_updates (index 9 = the 10th update), converges within 3 s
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


def run_filter(f: TargetMotionFilter, w_T_m0: pin.SE3, twist: np.ndarray, seconds: float, rng, noise) -> list:
    dt, out = 1 / 30, []
    for k in range(int(seconds / dt)):
        f.update(k * dt, noise(moved(w_T_m0, twist, k * dt), rng))
        out.append(f.estimate())
    return out


def ar1_noisy(rho: float = 0.9):
    """Time-correlated pose noise (AR(1), the same marginal std as ``noisy``): a one-step GA's estimate wanders
    from frame to frame rather than jumping independently."""
    state = {"p": np.zeros(3), "r": np.zeros(3)}

    def noise(T: pin.SE3, rng) -> pin.SE3:
        g = np.sqrt(1 - rho**2)
        state["p"] = rho * state["p"] + g * rng.normal(0, 0.001, 3)
        state["r"] = rho * state["r"] + g * rng.normal(0, 0.0025, 3)
        return pin.SE3(pin.exp3(state["r"]) @ T.rotation, T.translation + state["p"])

    return noise


@pytest.mark.parametrize(
    ("noise", "frac", "lin", "ang", "zero"),
    [(noisy, 0.15, 1e-4, 3e-4, 0.8), (ar1_noisy(0.5), 0.35, 4e-4, 1e-3, 0.5)],  # correlated noise: a looser bound
    ids=["white", "ar1"],
)
def test_a_still_target_with_noisy_estimates_feeds_forward_almost_nothing(noise, frac, lin, ang, zero):
    rng = np.random.default_rng(11)
    f = TargetMotionFilter()
    T = pin.SE3(pin.exp3(np.array([0.1, -0.2, 0.3])), np.array([1.5, 0.1, 0.4]))
    out = [e for e in run_filter(f, T, np.zeros(6), 30.0, rng, noise)[90:] if e.converged]
    assert len(out) > 600  # converged nearly all the time
    fed = np.array([e.twist for e in out])
    raw = np.array([e.raw for e in out])
    rms = lambda a: float(np.sqrt(np.mean(np.sum(a**2, axis=1))))  # noqa: E731
    # the filter's own velocity noise is there (the test would fail without the shrinkage) ...
    assert rms(raw[:, :3]) > 2e-4 and rms(raw[:, 3:]) > 5e-4
    # ... but what is fed forward is a small fraction of it (white noise: below 0.1 mm/s and 0.3 mrad/s RMS)
    assert rms(fed[:, :3]) < frac * rms(raw[:, :3]) and rms(fed[:, :3]) < lin
    assert rms(fed[:, 3:]) < frac * rms(raw[:, 3:]) and rms(fed[:, 3:]) < ang
    assert np.mean(np.all(fed == 0.0, axis=1)) > zero  # most frames: exactly nothing


@pytest.mark.parametrize(
    ("twist", "rtol"),
    [
        (np.array([0.0, 0.005, 0.0, 0.0, 0.0, 0.015]), 0.15),  # E3: ~5 mm/s and 0.015 rad/s at its fastest
        (np.array([0.05, 0.0, 0.0, 0.0, 0.0, 0.0]), 0.02),  # vs-mobile-target line: 0.05 m/s
        (np.array([0.02, -0.01, 0.01, 0.05, 0.0, -0.05]), 0.05),
    ],
)
def test_a_constant_velocity_target_feeds_forward_its_velocity_after_convergence(twist, rtol):
    rng = np.random.default_rng(12)
    f = TargetMotionFilter()
    T = pin.SE3(pin.exp3(np.array([0.1, -0.2, 0.3])), np.array([1.5, 0.1, 0.4]))
    out = run_filter(f, T, twist, 12.0, rng, noisy)
    late = np.array([e.twist for e in out[180:]])  # after 6 s
    assert all(e.converged for e in out[180:])
    for part in (slice(0, 3), slice(3, 6)):
        speed = np.linalg.norm(twist[part])
        if speed == 0.0:  # the still part: (almost) nothing
            assert np.sqrt(np.mean(np.sum(late[:, part] ** 2, axis=1))) < 1e-4
            continue
        fed = np.linalg.norm(late[:, part].mean(axis=0))
        assert abs(fed - speed) < rtol * speed, (fed, speed)


def test_twist_shrinkage_is_per_part_and_zero_turns_it_off():
    P = np.diag([1e-6] * 3 + [1e-4] * 3)  # std 1 mm/s and 10 mrad/s
    raw = np.array([0.01, 0.0, 0.0, 0.005, 0.0, 0.0])  # d² = 100 (linear) and 0.25 (angular)
    tw, d2 = shrink_twist(raw, P, 3.0)
    np.testing.assert_allclose(d2, [100.0, 0.25])
    np.testing.assert_allclose(tw, [0.01 * 0.97, 0, 0, 0, 0, 0])
    tw0, _ = shrink_twist(raw, P, 0.0)
    np.testing.assert_allclose(tw0, raw)
    assert np.all(shrink_twist(np.zeros(6), P, 3.0)[0] == 0.0)
    with pytest.raises(ValueError, match="twist_shrinkage"):
        TargetMotionConfig(twist_shrinkage=-1.0).validate()
