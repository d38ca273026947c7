"""vs_interfaces.kinematics: Q_E0 gives ʷT_E0 (Eq. 15); Pinocchio and PyBullet agree on the one URDF."""

import numpy as np
import pinocchio as pin
import pybullet as p
import pytest

from vs_interfaces.contract import (
    FRAME_CAMERA,
    FRAME_CAMERA_LEFT,
    FRAME_CAMERA_RIGHT,
    JOINT_NAMES,
    STEREO_BASELINE,
    W_T_E0,
)
from vs_interfaces.kinematics import ARMATURE, Q_E0, Q_E0_GUESS, urdf_path
from vs_sim.arm import PyBulletArm

FRAMES = (FRAME_CAMERA, "flange", FRAME_CAMERA_LEFT, FRAME_CAMERA_RIGHT, "link4", "link7")


@pytest.fixture(scope="module")
def bullet():
    c = p.connect(p.DIRECT)
    p.setGravity(0, 0, -9.81, physicsClientId=c)
    yield PyBulletArm(c)
    p.disconnect(c)


def random_configs(kin, n, seed=0):
    rng = np.random.default_rng(seed)
    return rng.uniform(kin.lower, kin.upper, size=(n, 7))


def test_urdf_joints_limits_and_frames(kin):
    assert urdf_path().endswith("robot/pa10.urdf")
    assert tuple(kin.model.names[1:]) == JOINT_NAMES
    np.testing.assert_allclose(np.degrees(kin.upper), [177, 94, 174, 137, 255, 165, 255])
    np.testing.assert_allclose(kin.lower, -kin.upper)
    np.testing.assert_allclose(kin.effort_limits, [200, 200, 80, 80, 15, 15, 10])
    np.testing.assert_allclose(kin.velocity_limits, [1, 1, 2, 2, 2 * np.pi, 2 * np.pi, 2 * np.pi])
    assert ARMATURE.shape == (7,)
    # at q = 0 the arm points straight up, the flange 1.317 m above the base, Σ_C 0.10 m further
    np.testing.assert_allclose(kin.w_T_frame(np.zeros(7), "flange").translation, [0, 0, 1.317], atol=1e-12)
    T0 = kin.w_T_c(np.zeros(7))
    np.testing.assert_allclose(T0.translation, [0, 0, 1.417], atol=1e-12)
    np.testing.assert_allclose(T0.rotation, np.eye(3), atol=1e-12)
    # the optical frames sit at ∓ baseline/2 along x_C with Σ_C's orientation
    q = random_configs(kin, 1, seed=3)[0]
    c_T_l = kin.w_T_c(q).actInv(kin.w_T_frame(q, FRAME_CAMERA_LEFT))
    c_T_r = kin.w_T_c(q).actInv(kin.w_T_frame(q, FRAME_CAMERA_RIGHT))
    np.testing.assert_allclose(c_T_l.translation, [-STEREO_BASELINE / 2, 0, 0], atol=1e-12)
    np.testing.assert_allclose(c_T_r.translation, [STEREO_BASELINE / 2, 0, 0], atol=1e-12)
    np.testing.assert_allclose(c_T_l.rotation, np.eye(3), atol=1e-12)


def test_q_e0_gives_w_T_e0(kin):
    T = kin.w_T_c(Q_E0).homogeneous
    np.testing.assert_allclose(T, W_T_E0, atol=1e-6)
    np.testing.assert_allclose(T, W_T_E0, atol=1e-12)  # hard-coded to full precision
    np.testing.assert_allclose(kin.q_e0, Q_E0)
    # well inside the limits, far from a singularity, elbow up (elbow above the shoulder-wrist line)
    assert kin.within_limits(Q_E0, margin=np.radians(40))
    assert np.linalg.svd(kin.w_J_c(Q_E0), compute_uv=False).min() > 0.15
    elbow = kin.w_T_frame(Q_E0, "link4").translation
    shoulder = kin.w_T_frame(Q_E0, "link2").translation
    wrist = kin.w_T_frame(Q_E0, "link6").translation
    line_z = np.interp(elbow[0], [shoulder[0], wrist[0]], [shoulder[2], wrist[2]])
    assert elbow[2] > line_z + 0.1


def test_solver_reproduces_q_e0(kin):
    q = kin.solve_ik(W_T_E0, Q_E0_GUESS)
    np.testing.assert_allclose(q, Q_E0, atol=1e-9)


def test_ik_rejects_unreachable_target(kin):
    far = pin.SE3(np.eye(3), np.array([3.0, 0.0, 0.5]))
    with pytest.raises(ValueError, match="did not converge"):
        kin.solve_ik(far, max_iter=60)


def test_bad_q_is_rejected(kin):
    with pytest.raises(ValueError, match="7 joint angles"):
        kin.w_T_c(np.zeros(6))
    with pytest.raises(ValueError, match="not finite"):
        kin.w_J_c([0, 0, np.nan, 0, 0, 0, 0])


def test_pybullet_and_pinocchio_agree_on_fk_and_jacobian(kin, bullet):
    for q in random_configs(kin, 60, seed=1):
        bullet.reset(q)
        for name in FRAMES:
            T_pin = kin.w_T_frame(q, name)
            T_bul = bullet.link_pose(name)
            np.testing.assert_allclose(T_bul.translation, T_pin.translation, atol=1e-6, err_msg=name)
            np.testing.assert_allclose(T_bul.rotation, T_pin.rotation, atol=1e-6, err_msg=name)
            J_pin = kin.w_J_frame(q, name)
            J_bul = bullet.link_jacobian(name, q)
            assert J_pin.shape == J_bul.shape == (6, 7)
            np.testing.assert_allclose(J_bul, J_pin, atol=1e-6, err_msg=name)


def test_jacobian_is_the_derivative_of_fk(kin):
    """ʷJ_C q̇ is the velocity of Σ_C's origin and its angular velocity (finite differences of FK)."""
    rng = np.random.default_rng(2)
    for q in random_configs(kin, 10, seed=2):
        qd = rng.normal(size=7)
        h = 1e-7
        T1, T2 = kin.w_T_c(q - h * qd), kin.w_T_c(q + h * qd)
        v = (T2.translation - T1.translation) / (2 * h)
        w = pin.log3(T2.rotation @ T1.rotation.T) / (2 * h)
        np.testing.assert_allclose(kin.w_J_c(q) @ qd, np.concatenate([v, w]), atol=1e-5)


def test_pybullet_and_pinocchio_agree_on_dynamics(kin, bullet):
    """Same masses, centres of mass and inertias in both (the sim's motor model uses Pinocchio's M(q))."""
    model, data = kin.model, kin.data
    rng = np.random.default_rng(4)
    for q in random_configs(kin, 20, seed=4):
        qd = rng.normal(size=7)
        M_pin = pin.crba(model, data, q)
        M_pin = np.triu(M_pin) + np.triu(M_pin, 1).T
        np.testing.assert_allclose(bullet.mass_matrix(q), M_pin, atol=1e-9)
        np.testing.assert_allclose(
            bullet.inverse_dynamics(q, qd, np.zeros(7)), pin.rnea(model, data, q, qd, np.zeros(7)), atol=1e-8
        )
