"""vs_recognition.mff: J_M of Eq. (1) against the factored per-individual rate and against a numerical
derivative of ᶜψ_M(q) = se3_to_psi(w_T_c(q)⁻¹ w_T_m) through Pinocchio's PA-10 kinematics."""

import numpy as np
import pytest

from vs_interfaces.kinematics import Q_E0
from vs_interfaces.paper import E1_START_C_PSI_M
from vs_interfaces.se3 import psi_to_se3, se3_to_psi
from vs_recognition.mff import Motion, camera_twist, j_m, motion_between, psi_rate, shift
from vs_recognition.pairing import JointSample


def c_psi_m(kin, q, w_T_m):
    return se3_to_psi(kin.w_T_c(q).inverse() * w_T_m)


def test_factored_rate_equals_the_explicit_jm_of_eq1(kin):
    rng = np.random.default_rng(0)
    q = Q_E0 + rng.uniform(-0.3, 0.3, 7)
    R, J = kin.w_T_c(q).rotation, kin.w_J_c(q)
    psi = np.concatenate([rng.uniform([-0.2, -0.2, 0.7], [0.2, 0.2, 1.5], (30, 3)), rng.uniform(-0.3, 0.3, (30, 3))], 1)
    q_dot = rng.normal(0, 0.3, 7)
    c_v, c_w = camera_twist(R, J, q_dot)
    np.testing.assert_allclose(psi_rate(psi, c_v, c_w), np.einsum("nij,j->ni", j_m(R, J, psi), q_dot), atol=1e-12)


@pytest.mark.parametrize("seed", [1, 2, 3, 4])
def test_jm_matches_the_numerical_derivative_along_random_q_dot(kin, seed):
    rng = np.random.default_rng(seed)
    q = Q_E0 + rng.uniform(-0.4, 0.4, 7)
    # a still marker somewhere in front of the camera, tilted
    c_T_m = psi_to_se3(
        [rng.uniform(-0.15, 0.15), rng.uniform(-0.1, 0.1), rng.uniform(0.8, 1.4), *rng.uniform(-0.25, 0.25, 3)]
    )
    w_T_m = kin.w_T_c(q) * c_T_m
    psi = c_psi_m(kin, q, w_T_m)
    q_dot = rng.normal(0, 0.5, 7)
    h = 1e-6
    numeric = (c_psi_m(kin, q + h * q_dot, w_T_m) - c_psi_m(kin, q - h * q_dot, w_T_m)) / (2 * h)
    analytic = j_m(kin.w_T_c(q).rotation, kin.w_J_c(q), psi[None])[0] @ q_dot  # Eq. (2)
    np.testing.assert_allclose(analytic, numeric, atol=1e-7)


def test_shift_predicts_the_next_frame_to_second_order(kin):
    """Eq. (3) over one 33 ms frame at a brisk hand motion: the error is O(Δt²), far below the motion."""
    rng = np.random.default_rng(5)
    q = Q_E0.copy()
    w_T_m = kin.w_T_c(q) * psi_to_se3(E1_START_C_PSI_M)
    q_dot = rng.normal(0, 0.3, 7)
    dt = 1 / 30
    before, after = c_psi_m(kin, q, w_T_m), c_psi_m(kin, q + q_dot * dt, w_T_m)
    pred = shift(before[None], Motion(kin.w_T_c(q).rotation, kin.w_J_c(q), q_dot, dt))[0]
    moved = np.abs(after - before).max()
    assert moved > 5e-3  # the motion is real (several mm / several 1e-3 in ε) ...
    assert np.abs(pred - after).max() < 0.05 * moved  # ... and the prediction removes > 95 % of it


def test_shift_with_zero_motion_is_identity_and_keeps_eps_in_the_unit_ball():
    psi = np.array([[0.0, 0.0, 1.0, 0.1, 0.2, 0.3], [0.1, 0.0, 1.2, 0.57, 0.57, 0.57]])
    J = np.random.default_rng(0).normal(size=(6, 7))
    np.testing.assert_allclose(shift(psi, Motion(np.eye(3), J, np.zeros(7), 1 / 30)), psi, atol=1e-15)
    big = shift(psi, Motion(np.eye(3), J, np.full(7, 30.0), 1.0))
    assert np.all(np.linalg.norm(big[:, 3:], axis=1) <= 0.999 + 1e-12)


def test_motion_rejects_bad_arrays():
    with pytest.raises(ValueError, match="Motion"):
        Motion(np.eye(3), np.zeros((6, 7)), np.zeros(6), 0.03)
    with pytest.raises(ValueError, match="finite"):
        Motion(np.eye(3), np.zeros((6, 7)), np.full(7, np.nan), 0.03)
    with pytest.raises(ValueError, match="dt"):
        Motion(np.eye(3), np.zeros((6, 7)), np.zeros(7), -1.0)


def test_motion_between_frames(kin):
    prev = JointSample(0, Q_E0, np.full(7, 0.1))
    cur = JointSample(33_333_333, Q_E0 + 0.2 / 30, np.full(7, 0.3))
    m, why = motion_between(kin, prev, cur, 1 / 30, "previous")
    assert why == "" and np.allclose(m.q_dot, 0.1)
    m, why = motion_between(kin, prev, cur, 1 / 30, "mean")
    assert why == "" and np.allclose(m.q_dot, 0.2)
    np.testing.assert_allclose(m.w_J_c, kin.w_J_c(Q_E0))
    for args, text in (
        ((None, cur, 1 / 30, "previous"), "previous pair"),
        ((prev, None, 1 / 30, "mean"), "this pair"),
        ((prev, cur, 0.5, "previous"), "exceeds"),
        ((prev, cur, 0.0, "previous"), "not positive"),
    ):
        m, why = motion_between(kin, *args)
        assert m is None and text in why
