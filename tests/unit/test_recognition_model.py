"""vs_recognition.model: the vectorised marker model agrees with Pinocchio and the suite's StereoRig."""

import numpy as np
import pinocchio as pin
import pytest

from vs_interfaces.camera import Pinhole, StereoRig
from vs_interfaces.contract import MARKER_BALL_RADIUS, MARKER_BALLS
from vs_interfaces.se3 import psi_to_se3
from vs_recognition.model import (
    BALL_NAMES,
    ball_centres,
    cross,
    eta_of,
    project_model,
    project_to_unit_ball,
    rotate,
    rotations,
)

RIG = StereoRig(Pinhole.from_hfov(320, 240, 38.0), 0.15)


def random_psi(rng, n):
    eps = rng.uniform(-0.5, 0.5, (n, 3))
    return np.concatenate([rng.uniform([-0.3, -0.2, 0.6], [0.3, 0.2, 1.6], (n, 3)), eps], axis=1)


def test_rotations_match_pinocchio_quaternions():
    rng = np.random.default_rng(0)
    psi = random_psi(rng, 50)
    R = rotations(psi[:, 3:])
    for i in range(50):
        np.testing.assert_allclose(R[i], psi_to_se3(psi[i]).rotation, atol=1e-12)
    np.testing.assert_allclose(rotate(psi[:, 3:], psi[:, :3]), np.einsum("nij,nj->ni", R, psi[:, :3]), atol=1e-12)


def test_cross_matches_numpy_and_unit_ball_projection_keeps_eta_real():
    rng = np.random.default_rng(1)
    a, b = rng.normal(size=(20, 3)), rng.normal(size=(20, 3))
    np.testing.assert_allclose(cross(a, b), np.cross(a, b), atol=1e-12)
    eps = rng.normal(size=(100, 3))  # many outside the unit ball
    out = project_to_unit_ball(eps)
    assert np.all(np.linalg.norm(out, axis=1) <= 0.999 + 1e-12)
    inside = np.linalg.norm(eps, axis=1) <= 0.999
    np.testing.assert_array_equal(out[inside], eps[inside])
    assert np.all(np.isfinite(eta_of(out))) and np.all(eta_of(out) >= 0)


def test_ball_centres_are_the_marker_transformed_by_psi():
    rng = np.random.default_rng(2)
    psi = random_psi(rng, 10)
    c = ball_centres(psi)
    for i in range(10):
        T = psi_to_se3(psi[i])
        for k, name in enumerate(BALL_NAMES):
            np.testing.assert_allclose(c[i, k], T.act(MARKER_BALLS[name]), atol=1e-12)


def test_projection_matches_the_stereo_rig_and_radius_is_fx_r_over_z():
    rng = np.random.default_rng(3)
    psi = random_psi(rng, 10)
    proj = project_model(psi, RIG)
    left, right = RIG.project(ball_centres(psi))
    np.testing.assert_allclose(proj.u[0], left[..., 0], atol=1e-9)
    np.testing.assert_allclose(proj.v[0], left[..., 1], atol=1e-9)
    np.testing.assert_allclose(proj.u[1], right[..., 0], atol=1e-9)
    np.testing.assert_allclose(proj.v[1], right[..., 1], atol=1e-9)
    np.testing.assert_allclose(proj.ru, RIG.camera.fx * MARKER_BALL_RADIUS / ball_centres(psi)[..., 2])
    # disparity u_left - u_right = fx b / z
    np.testing.assert_allclose(proj.u[0] - proj.u[1], RIG.camera.fx * RIG.baseline / proj.z, rtol=1e-12)


def test_pinocchio_is_the_reference_for_single_poses():
    psi = np.array([0.01, -0.02, 1.1, 0.1, -0.05, 0.2])
    T = psi_to_se3(psi)
    q = pin.Quaternion(T.rotation)
    assert q.w >= 0
    np.testing.assert_allclose([q.x, q.y, q.z], psi[3:], atol=1e-12)


def test_silhouette_ellipse_is_the_section_of_the_spheres_tangent_cone():
    """Every point of the unit circle mapped by (xn, yn) + M p lies on the cone of rays tangent to the sphere
    (angle asin(r/d) to its centre), for spheres far off the axis; 'circle' is the r/z disc at the centre."""
    from vs_recognition.model import silhouettes

    rng = np.random.default_rng(5)
    r = MARKER_BALL_RADIUS
    p = np.stack([rng.uniform(-0.5, 0.5, 50), rng.uniform(-0.4, 0.4, 50), rng.uniform(0.5, 1.5, 50)], axis=-1)
    xn, yn, m00, m01, m11 = silhouettes(p[:, 0], p[:, 1], p[:, 2], r)
    t = np.linspace(0, 2 * np.pi, 90, endpoint=False)
    cu, cv = np.cos(t), np.sin(t)
    ex = xn[:, None] + m00[:, None] * cu + m01[:, None] * cv
    ey = yn[:, None] + m01[:, None] * cu + m11[:, None] * cv
    rays = np.stack([ex, ey, np.ones_like(ex)], axis=-1)
    rays /= np.linalg.norm(rays, axis=-1, keepdims=True)
    d = np.linalg.norm(p, axis=-1)
    cos_angle = np.einsum("nsi,ni->ns", rays, p / d[:, None])
    np.testing.assert_allclose(
        cos_angle, np.broadcast_to(np.sqrt(1 - (r / d[:, None]) ** 2), cos_angle.shape), atol=1e-12
    )
    # on the axis, both forms are the disc of radius r / sqrt(z² - r²) ~ r / z
    xc, yc, c00, c01, c11 = silhouettes(p[:, 0], p[:, 1], p[:, 2], r, "circle")
    np.testing.assert_allclose(xc, p[:, 0] / p[:, 2])
    np.testing.assert_allclose(c00, r / p[:, 2])
    assert np.all(c01 == 0) and np.array_equal(c00, c11)
    e = silhouettes(np.zeros(1), np.zeros(1), np.ones(1), r)
    np.testing.assert_allclose([e[2][0], e[4][0]], r / np.sqrt(1 - r * r), rtol=1e-12)
    with pytest.raises(ValueError, match="silhouette"):
        silhouettes(p[:, 0], p[:, 1], p[:, 2], r, "square")


@pytest.mark.parametrize("silhouette", ["ellipse", "circle"])
def test_the_compiled_projection_is_the_numpy_formulation_bit_for_bit(silhouette):
    """kernels.project_population (project_model) gives exactly the floats of the numpy formulation: over the
    working range, behind the camera (the minimum depth), at the optical axis and with |ε| > 1 (η clipped)."""
    rng = np.random.default_rng(4)
    n = 4000
    psi = np.column_stack(
        [
            rng.uniform(-0.4, 0.4, n),
            rng.uniform(-0.4, 0.4, n),
            rng.uniform(-0.2, 2.0, n),
            rng.uniform(-0.7, 0.7, (n, 3)),
        ]
    )
    psi[:5, 3:] = 0.0  # no rotation
    psi[5:10, :2] = 0.0  # the hub on the optical axis
    psi[10:15, 3:] = 0.8  # |ε| > 1
    fast = project_model(psi, RIG, silhouette=silhouette, rods=True)
    ref = project_model(psi, RIG, silhouette=silhouette, rods=True, compiled=False)
    for name in ("u", "v", "ru", "rv", "z", "xn", "yn", "m00", "m01", "m11", "dist"):
        assert np.array_equal(getattr(fast, name), getattr(ref, name)), name
    for name in ("ex", "ey", "hx", "hy", "half_width", "visible", "centre", "hub", "nearest", "axis", "length"):
        assert np.array_equal(getattr(fast.rods, name), getattr(ref.rods, name)), name
    assert project_model(psi, RIG, silhouette=silhouette).rods is None
