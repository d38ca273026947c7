"""vs_recognition.recogniser on images rendered by vs_sim's camera code: the 1-Step GA converges from a
random population, MFF keeps the estimate on a moving hand camera where the plain GA lags (and the estimate says
where MFF predicted the marker), and the classical baseline measures the same poses (or says it lost them)."""

import numpy as np
import pinocchio as pin
import pytest

from vs_interfaces.kinematics import Q_E0
from vs_interfaces.paper import E1_START_C_PSI_M
from vs_interfaces.se3 import psi_to_se3, se3_to_psi
from vs_recognition import mff, viz
from vs_recognition.ga import GAConfig
from vs_recognition.mff import Motion
from vs_recognition.recogniser import BaselineRecogniser, Recogniser

E1_START = np.array(E1_START_C_PSI_M)


def errors(psi_est, psi_true):
    pos = np.linalg.norm(psi_est[:3] - psi_true[:3])
    ang = np.degrees(np.linalg.norm(pin.log3(psi_to_se3(psi_true).rotation.T @ psi_to_se3(psi_est).rotation)))
    return pos, ang


CONVERGE_POSES = [E1_START, np.array([0.05, -0.05, 1.3, -0.1, 0.15, 0.05]), np.array([0.0, 0.03, 0.85, 0.2, 0.1, -0.2])]


@pytest.mark.slow
def test_converges_from_a_random_population_within_60_frames(scene):
    """A fresh GA on a still pair, 12 seeds per pose: at least three in four converge within 60 frames (2 s at
    30 fps), at least two in three at every pose. The seeds are fixed, so the count is deterministic."""
    counts = []
    for psi in CONVERGE_POSES:
        L, R = scene.render(psi_to_se3(psi))
        ok = 0
        for seed in range(12):
            rec = Recogniser(scene.rig, GAConfig(seed=seed))
            first = rec.step(L, R)
            assert not first.valid  # a random population does not match
            for _ in range(59):
                est = rec.step(L, R)
            assert est.generation == 59 and not est.mff_applied
            pos, ang = errors(est.psi, psi)
            ok += bool(est.valid and est.fitness >= 0.85 and pos < 0.01 and ang < 2.0)
        counts.append(ok)
    assert min(counts) >= 8 and sum(counts) >= 27, counts


def camera_sweep(kin, n, dt=1 / 30):
    """q(t) of a hand sweep: 0.2 m/s along x_C while turning at 20°/s about -y_C (towards the marker, so it
    stays in view), through J⁺ of that twist."""
    q, qs, q_dots = Q_E0.copy(), [], []
    for _ in range(n):
        J = kin.w_J_c(q)
        R = kin.w_T_c(q).rotation
        twist = np.concatenate([R @ np.array([0.2, 0.0, 0.0]), R @ np.array([0.0, -np.radians(20.0), 0.0])])
        q_dot = np.linalg.pinv(J) @ twist
        qs.append(q.copy())
        q_dots.append(q_dot)
        q = q + q_dot * dt
    return np.array(qs), np.array(q_dots)


def test_mff_tracks_a_moving_hand_camera_better_than_the_plain_ga(scene, kin):
    """Still marker, camera sweeping (known q, q̇ per frame): with MFF the error stays small; without it
    the GA chases the apparent motion and lags (the paper's Table 3 effect)."""
    dt, n_still, n_move = 1 / 30, 60, 30
    w_T_m = kin.w_T_c(Q_E0) * psi_to_se3(E1_START)
    qs, q_dots = camera_sweep(kin, n_move, dt)
    still = scene.render_world(kin.w_T_c(Q_E0), w_T_m)
    moving = [scene.render_world(kin.w_T_c(q), w_T_m) for q in qs]
    truth = [se3_to_psi(kin.w_T_c(q).inverse() * w_T_m) for q in qs]
    result = {}
    for use_mff in (True, False):
        rec = Recogniser(scene.rig, GAConfig(seed=3))
        for _ in range(n_still):
            est = rec.step(*still)
        assert est.valid
        errs, fits = [], []
        for k in range(n_move):
            # the interval before frame k: from the still start (k = 0) or from frame k-1
            q_prev, qd_prev = (Q_E0, q_dots[0] * 0) if k == 0 else (qs[k - 1], q_dots[k - 1])
            motion = Motion(kin.w_T_c(q_prev).rotation, kin.w_J_c(q_prev), qd_prev, dt) if use_mff else None
            est = rec.step(*moving[k], motion)
            assert est.mff_applied == use_mff
            errs.append(errors(est.psi, truth[k])[0])
            fits.append(est.fitness)
        result[use_mff] = (np.median(errs[5:]), np.mean(fits[5:]))
    (err_mff, fit_mff), (err_plain, fit_plain) = result[True], result[False]
    assert err_mff < 0.01 and fit_mff > 0.85, result
    assert err_mff < 0.5 * err_plain and fit_mff > fit_plain + 0.05, result


def test_the_estimate_carries_the_mff_prediction_it_used_and_viz_draws_it(scene, kin):
    """``Estimate.mff_prediction``: the previous estimate moved by this frame's MFF shift (Eq. 3); none without MFF
    or without a previous estimate. ``viz.recogniser_scene`` draws the step's population and that prediction."""
    L, R = scene.render(psi_to_se3(E1_START))
    rec = Recogniser(scene.rig, GAConfig(seed=5))
    motion = Motion(kin.w_T_c(Q_E0).rotation, kin.w_J_c(Q_E0), np.full(7, 0.1), 1 / 30)
    first = rec.step(L, R, motion)  # MFF shifts the population, but there is no previous estimate to predict
    assert first.mff_applied and first.mff_prediction is None
    plain = rec.step(L, R)
    assert not plain.mff_applied and plain.mff_prediction is None
    est = rec.step(L, R, motion)
    np.testing.assert_allclose(est.mff_prediction, mff.shift(plain.psi[None], motion)[0], atol=1e-12)
    assert np.linalg.norm(est.mff_prediction[:3] - plain.psi[:3]) > 1e-3  # the shift moved it
    sc = viz.recogniser_scene(rec, est)
    np.testing.assert_allclose(sc.prediction, viz.balls_in_camera(est.mff_prediction))
    np.testing.assert_allclose(sc.population, rec.ga.population[:, :3])
    np.testing.assert_allclose(sc.balls, viz.balls_in_camera(est.psi))
    assert viz.recogniser_scene(rec, plain).prediction is None


def test_baseline_measures_the_pose_and_says_when_it_lost_it(scene):
    psi = E1_START
    L, R = scene.render(psi_to_se3(psi))
    base = BaselineRecogniser(scene.rig)
    est = base.step(L, R)
    pos, ang = errors(est.psi, psi)
    assert est.valid and est.estimator == "baseline"
    assert pos < 0.005 and ang < 1.0 and est.fitness > 0.85
    off = np.array([0.3, 0.0, 0.8, 0.0, 0.0, 0.0])  # the red ball leaves the image
    L2, R2 = scene.render(psi_to_se3(off))
    lost = base.step(L2, R2)
    assert not lost.valid and "red" in base.baseline.estimate(L2, R2).reason  # the baseline says why
    np.testing.assert_allclose(lost.psi, est.psi)  # repeats the last pose found
    assert lost.generation == est.generation + 1


def test_bad_images_raise_before_touching_the_population(scene):
    L, R = scene.render(psi_to_se3(E1_START))
    rec = Recogniser(scene.rig, GAConfig(seed=4))
    rec.step(L, R)
    before = rec.ga.population.copy()
    with pytest.raises(ValueError):
        rec.step(L[:, :100], R)
    np.testing.assert_array_equal(rec.ga.population, before)
    assert rec.ga.generation == 1
