"""The 3-D marker model seen by the stereo rig, vectorised over a population of poses (no rclpy).

A candidate pose is ψ = [x, y, z, ε1, ε2, ε3] = ᶜψ_M, the marker frame Σ_M in the camera frame Σ_C (the
stereo midpoint, optical convention), with the unit quaternion (η, ε), η = sqrt(1 - |ε|²) >= 0 (paper
Sec. 2). The model is the suite's marker (``contract.MARKER_BALLS``, ``MARKER_BALL_RADIUS``,
``MARKER_COLOURS``): three balls at known points of Σ_M.

For single poses the suite converts with Pinocchio (``vs_interfaces.se3``); here a whole population
(N poses) is converted at once, which Pinocchio has no batched call for, so the quaternion -> rotation
formula is written out with numpy (checked against Pinocchio in the unit tests).

Projection uses ``vs_interfaces.camera.StereoRig``'s conventions (left/right optical centres at ∓ b/2 along
x_C, same orientation). ``Projection`` carries each ball's centre in pixels (``u``, ``v``, the pinhole image
of the sphere's centre) and its *silhouette* in normalised image coordinates (x/z, y/z): the centre
(``xn``, ``yn``) and a symmetric 2x2 matrix M (``m00``, ``m01``, ``m11``) that maps the unit disc onto it,
so a model point of the fitness's unit pattern p lands at (xn, yn) + M p before the lens (distortion, K).

The silhouette of a sphere of radius r whose centre is at distance d, at angle θ off the optical axis, is
the section of its tangent cone (half-angle α, sin α = r/d) with the image plane: an ellipse whose
radial semi-axis is sin α cos α / (cos²θ − sin²α), whose tangential one is sin α / sqrt(cos²θ − sin²α),
and whose centre lies at sin θ cos θ / (cos²θ − sin²α) from the principal point (``silhouette="ellipse"``,
the default). Near the axis both semi-axes are r/z (fx·r/z pixels): ``silhouette="circle"`` uses that
small-angle disc at the projected centre. The difference is the 1/cos θ elongation of the radial axis:
+0.9 % (0.1 px) for a ball 150 mm off the axis at 1.1 m, which pulls the depth towards the camera (the
circle's share of the depth bias: ``benchmarks/bench_bias.py --isolate``, table in the README).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from vs_interfaces.camera import StereoRig
from vs_interfaces.contract import MARKER_BALL_RADIUS, MARKER_BALLS, MARKER_COLOURS, MARKER_ROD_RADIUS

from . import kernels

#: Ball order used everywhere in this package.
BALL_NAMES: tuple[str, ...] = ("red", "green", "blue")
#: (3, 3) ball centres in Σ_M, rows in ``BALL_NAMES`` order [m].
M_P_BALLS: np.ndarray = np.stack([MARKER_BALLS[k] for k in BALL_NAMES])
#: (3, 3) nominal ball colours, rows in ``BALL_NAMES`` order (0..255 RGB).
BALL_RGB: np.ndarray = np.array([MARKER_COLOURS[k] for k in BALL_NAMES], dtype=float)

#: Smallest depth a ball centre is projected at [m] (guards individuals that put a ball behind the camera).
MIN_DEPTH = 0.05


def eta_of(eps: np.ndarray) -> np.ndarray:
    """η = sqrt(1 - |ε|²) >= 0 for ε of shape (..., 3) (|ε| > 1 is treated as 1)."""
    return np.sqrt(np.clip(1.0 - np.einsum("...i,...i->...", eps, eps), 0.0, 1.0))


def project_to_unit_ball(eps: np.ndarray, max_norm: float = 0.999) -> np.ndarray:
    """Scale every ε (..., 3) whose norm exceeds ``max_norm`` back onto that sphere (keeps η >= 0 real)."""
    n = np.linalg.norm(eps, axis=-1, keepdims=True)
    return eps * np.minimum(1.0, max_norm / np.maximum(n, 1e-300))


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a × b for (..., 3) arrays (numpy's ``np.cross`` is several times slower on small arrays)."""
    out = np.empty(np.broadcast_shapes(a.shape, b.shape))
    out[..., 0] = a[..., 1] * b[..., 2] - a[..., 2] * b[..., 1]
    out[..., 1] = a[..., 2] * b[..., 0] - a[..., 0] * b[..., 2]
    out[..., 2] = a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]
    return out


def rotate(eps: np.ndarray, v: np.ndarray) -> np.ndarray:
    """R(η(ε), ε) v for (..., 3) arrays, without forming R: v + 2η (ε × v) + 2 ε × (ε × v)."""
    eta = eta_of(eps)[..., None]
    t = 2.0 * cross(eps, v)
    return v + eta * t + cross(eps, t)


def rotations(eps: np.ndarray) -> np.ndarray:
    """Rotation matrices (..., 3, 3) of the unit quaternions (η(ε), ε):
    R = (η² - εᵀε) I + 2 ε εᵀ + 2 η S(ε)."""
    eps = np.asarray(eps, dtype=float)
    eta = eta_of(eps)
    x, y, z = eps[..., 0], eps[..., 1], eps[..., 2]
    R = np.empty(eps.shape[:-1] + (3, 3))
    R[..., 0, 0] = 1.0 - 2.0 * (y * y + z * z)
    R[..., 1, 1] = 1.0 - 2.0 * (x * x + z * z)
    R[..., 2, 2] = 1.0 - 2.0 * (x * x + y * y)
    R[..., 0, 1] = 2.0 * (x * y - eta * z)
    R[..., 1, 0] = 2.0 * (x * y + eta * z)
    R[..., 0, 2] = 2.0 * (x * z + eta * y)
    R[..., 2, 0] = 2.0 * (x * z - eta * y)
    R[..., 1, 2] = 2.0 * (y * z - eta * x)
    R[..., 2, 1] = 2.0 * (y * z + eta * x)
    return R


def ball_centres(psi: np.ndarray, m_p_balls: np.ndarray = M_P_BALLS) -> np.ndarray:
    """Ball centres in Σ_C for a population ψ (N, 6) -> (N, 3 balls, 3): ᶜp_k = ᶜr_M + ᶜR_M ᵐp_k."""
    psi = np.atleast_2d(np.asarray(psi, dtype=float))
    R = rotations(psi[:, 3:6])
    return psi[:, None, 0:3] + np.einsum("nij,kj->nki", R, m_p_balls)


@dataclass(frozen=True)
class Projection:
    """Where the model lands in both images, for N individuals.

    ``u``, ``v``: (2 cameras [left, right], N, 3 balls) pixel coordinates of the ball centres (ideal pinhole);
    ``ru``, ``rv``: (N, 3) small-angle apparent ball radius fx·r/z, fy·r/z in pixels (the same in both
    cameras, which share depth); ``z``: (N, 3) ball-centre depths [m]; ``xn``, ``yn``, ``m00``, ``m01``,
    ``m11``: (2, N, 3) each ball's silhouette in normalised image coordinates, centre and unit-disc matrix
    (see the module docstring); ``dist``: (2, N, 3) each ball centre's distance from each camera's centre,
    which orders the balls where their silhouettes overlap (the nearer one hides the other)."""

    u: np.ndarray
    v: np.ndarray
    ru: np.ndarray
    rv: np.ndarray
    z: np.ndarray
    xn: np.ndarray
    yn: np.ndarray
    m00: np.ndarray
    m01: np.ndarray
    m11: np.ndarray
    dist: np.ndarray  #: (2, N, 3) distance of each ball's centre from each camera's optical centre [m]
    rods: RodImages | None = None  #: where each ball's rod leaves it, in both images (``project_model(rods=True)``)


@dataclass(frozen=True)
class RodImages:
    """The rod that joins ball k to the marker's centre H, seen from each camera: a cylinder of radius r_rod
    along the unit axis a_k (from the ball's centre C_k towards H), from where it enters the sphere
    (|C_k + s a_k - C_k| = s >= sqrt(r² - r_rod²)) to H.

    2-D, for a cheap first test (normalised units): the images of E_k = C_k + r a_k (``ex``, ``ey``) and of
    H (``hx``, ``hy``), and ``half_width`` = r_rod / (the rod's smallest depth) × 1/cos(its largest angle
    off the optical axis), a bound on the half-width of the rod's image.

    3-D, for the exact test (``Fitness`` casts each candidate sample's ray at the rod and at the ball):
    ``centre`` (2, N, 3, 3) each ball's centre in each camera's frame, ``hub`` (2, N, 3) H there, ``axis``
    (N, 3, 3) a_k (the same in both frames), ``length`` (N, 3) |H - C_k|, ``nearest`` (2, N, 3) the rod's
    smallest distance from each camera's centre (a rod farther than a ball's tangent points, the farthest
    points of it a camera sees, cannot cover that ball).

    ``visible`` (2, N, 3): some of the rod near its ball can face the camera (the angle between a_k and the
    view ray at E_k below 90° + asin(r_rod / r), with a small margin); where it cannot, the ball hides the
    rod from that camera."""

    ex: np.ndarray
    ey: np.ndarray
    hx: np.ndarray
    hy: np.ndarray
    half_width: np.ndarray
    visible: np.ndarray
    centre: np.ndarray
    hub: np.ndarray
    nearest: np.ndarray
    axis: np.ndarray
    length: np.ndarray
    radius: float  #: the balls' radius r [m]
    rod_radius: float  #: r_rod [m]

    def covers(self, d: np.ndarray, c, n, k, j) -> np.ndarray:
        """(M,) bool: the rays t d (M, 3) of camera c meet rod j of individual n before ball k (index arrays of
        length M; ``rod_before_ball``)."""
        return self.covers_rows(d, (c, n, k, j), np.arange(len(d)))

    def covers_rows(self, d: np.ndarray, rows: tuple, row: np.ndarray) -> np.ndarray:
        """``covers`` for rays that share their (camera, individual, ball k, rod j): ray i belongs to the
        ``row[i]``-th of the index arrays ``rows`` = (c, n, k, j); each row's geometry is gathered once."""
        c, n, k, j = rows
        geometry = (self.centre[c, n, k], self.centre[c, n, j], self.axis[n, j], self.length[n, j])
        return rod_before_ball(d, *(g[row] for g in geometry), self.radius, self.rod_radius)


def _obliquity(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(...,) the larger of |p| / p_z over the points a, b (..., 3): 1 / cos of the angle off the optical axis."""
    return np.maximum(*(np.linalg.norm(p, axis=-1) / np.maximum(p[..., 2], MIN_DEPTH) for p in (a, b)))


def _segment_distance(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(...,) distance of the origin from the segments a-b (..., 3)."""
    ab = b - a
    t = np.clip(-np.einsum("...i,...i->...", a, ab) / np.maximum(np.einsum("...i,...i->...", ab, ab), 1e-18), 0, 1)
    return np.linalg.norm(a + t[..., None] * ab, axis=-1)


def rod_images(c_p: np.ndarray, hub: np.ndarray, half_b: float, radius: float, rod_radius: float) -> RodImages:
    """``RodImages`` for ball centres ``c_p`` (N, 3, 3) and marker centres ``hub`` (N, 3) in Σ_C."""
    to_hub = hub[:, None, :] - c_p
    length = np.linalg.norm(to_hub, axis=-1)
    axis = to_hub / np.maximum(length, 1e-12)[..., None]
    e = c_p + radius * axis  # (N, 3, 3)
    margin = -rod_radius / radius - 0.02  # cos(90° + asin(r_rod / r)), less a margin for the ray's spread
    # both cameras at once, along a leading axis: the left, then the right optical centre along x_C
    o_x = np.array([-half_b, half_b])
    shift = np.zeros((2, 1, 1, 3))
    shift[..., 0] = o_x[:, None, None]
    ez = np.maximum(e[..., 2], MIN_DEPTH)  # (N, 3): the same depth from both cameras
    hz = np.maximum(hub[:, None, 2], MIN_DEPTH)
    to_cam = shift - e  # (2, N, 3, 3)
    cos_view = np.einsum("cnki,cnki->cnk", axis[None], to_cam) / np.maximum(np.linalg.norm(to_cam, axis=-1), 1e-12)
    e_c, hub_c = e - shift, hub[:, None, :] - shift  # (2, N, 3, 3), (2, N, 1, 3) in each camera's frame
    shape = (2,) + ez.shape
    return RodImages(
        ex=(e[..., 0] - o_x[:, None, None]) / ez,
        ey=np.broadcast_to(e[..., 1] / ez, shape).copy(),
        hx=np.broadcast_to((hub[:, None, 0] - o_x[:, None, None]) / hz, shape).copy(),
        hy=np.broadcast_to(hub[:, None, 1] / hz, shape).copy(),
        # r_rod / depth, widened by the obliquity of the rod's farthest-off-axis end: a rod seen off the axis
        # looks wider by up to 1/cos of that angle (a bound, not the exact width)
        half_width=rod_radius / np.minimum(ez, hz) * _obliquity(e_c, hub_c) * 1.02,
        visible=cos_view > margin,
        centre=c_p - shift,
        hub=hub - shift[:, 0],
        nearest=_segment_distance(e_c, hub_c) - rod_radius,
        axis=axis,
        length=length,
        radius=radius,
        rod_radius=rod_radius,
    )


SILHOUETTES = ("ellipse", "circle")


def silhouettes(x: np.ndarray, y: np.ndarray, z: np.ndarray, radius: float, kind: str = "ellipse"):
    """Silhouette of spheres of ``radius`` centred at (x, y, z) in a camera's optical frame (arrays of one
    shape): normalised centre (xn, yn) and unit-disc matrix (m00, m01, m11)."""
    if kind == "circle":
        inv_z = 1.0 / z
        k = radius * inv_z
        return x * inv_z, y * inv_z, k, np.zeros_like(k), k
    if kind != "ellipse":
        raise ValueError(f"silhouette must be one of {SILHOUETTES}, got {kind!r}")
    rho2 = x * x + y * y
    d2 = rho2 + z * z
    sin2_a = np.minimum(radius * radius / d2, 0.99)
    cos2_t = z * z / d2
    den = np.maximum(cos2_t - sin2_a, 1e-6)
    sin_a, cos_a = np.sqrt(sin2_a), np.sqrt(1.0 - sin2_a)
    a_rad = sin_a * cos_a / den  # radial semi-axis
    b_tan = sin_a / np.sqrt(den)  # tangential semi-axis
    rho = np.sqrt(rho2)
    inv_rho = 1.0 / np.maximum(rho, 1e-12)
    er_x = np.where(rho > 1e-12, x * inv_rho, 1.0)
    er_y = np.where(rho > 1e-12, y * inv_rho, 0.0)
    centre = np.sqrt(cos2_t * (1.0 - cos2_t)) / den  # sin θ cos θ / (cos²θ - sin²α)
    diff = a_rad - b_tan
    return (centre * er_x, centre * er_y, b_tan + diff * er_x * er_x, diff * er_x * er_y, b_tan + diff * er_y * er_y)


def project_model(
    psi: np.ndarray,
    rig: StereoRig,
    radius: float = MARKER_BALL_RADIUS,
    m_p_balls: np.ndarray = M_P_BALLS,
    silhouette: str = "ellipse",
    rods: bool = False,
    rod_radius: float = MARKER_ROD_RADIUS,
    *,
    compiled: bool = True,
) -> Projection:
    """Project the marker's balls for a population ψ (N, 6) into the left and right image (``rods``: and
    where each ball's rod covers it, ``RodImages``). ``compiled``: one compiled loop over the individuals
    (``kernels.project_population``); else the numpy formulation it computes bit for bit
    (``tests/unit/test_recognition_model.py`` holds the two to that)."""
    if silhouette not in SILHOUETTES:
        raise ValueError(f"silhouette must be one of {SILHOUETTES}, got {silhouette!r}")
    psi = np.ascontiguousarray(np.atleast_2d(np.asarray(psi, dtype=float)))
    if not compiled:
        arrays, rod_images_ = _project_numpy(psi, rig, radius, m_p_balls, silhouette, rods, rod_radius)
        return Projection(*arrays, rods=rod_images_)
    cam = rig.camera
    arrays, rod = kernels.project_population(
        psi,
        np.ascontiguousarray(m_p_balls, dtype=float),
        float(cam.fx),
        float(cam.fy),
        float(cam.cx),
        float(cam.cy),
        0.5 * rig.baseline,
        float(radius),
        MIN_DEPTH,
        silhouette == "ellipse",
        bool(rods),
        float(rod_radius),
    )
    return Projection(
        *arrays, rods=RodImages(*rod, radius=float(radius), rod_radius=float(rod_radius)) if rods else None
    )


def _project_numpy(psi, rig, radius, m_p_balls, silhouette, rods, rod_radius):
    """``project_model(compiled=False)``: (Projection's arrays in field order, RodImages or None)."""
    c_p = ball_centres(psi, m_p_balls)  # (N, 3, 3)
    cam = rig.camera
    z = np.maximum(c_p[..., 2], MIN_DEPTH)
    inv_z = 1.0 / z
    half_b = 0.5 * rig.baseline
    x = np.stack([c_p[..., 0] + half_b, c_p[..., 0] - half_b])  # the left optical centre is at -b/2 along x_C
    y = np.broadcast_to(c_p[..., 1], x.shape)
    u = x * (cam.fx * inv_z) + cam.cx
    v = y * (cam.fy * inv_z) + cam.cy
    zz = np.broadcast_to(z, x.shape)
    xn, yn, m00, m01, m11 = silhouettes(x, y, zz, radius, silhouette)
    dist = np.sqrt(x * x + y * y + zz * zz)
    rod_images_ = rod_images(c_p, psi[:, :3], half_b, radius, rod_radius) if rods else None
    return (u, v, cam.fx * radius * inv_z, cam.fy * radius * inv_z, z, xn, yn, m00, m01, m11, dist), rod_images_


def rod_before_ball(
    d: np.ndarray, ball: np.ndarray, rod_ball: np.ndarray, axis: np.ndarray, length: np.ndarray, r: float, r_rod: float
) -> np.ndarray:
    """(M,) bool: the rays t d (t > 0, from the camera's centre; d (M, 3)) meet the rod -- the cylinder of radius
    r_rod about ``rod_ball`` + s ``axis``, sqrt(r² - r_rod²) <= s <= ``length`` (from where it enters its ball to
    the hub), its side or an end -- before the sphere of radius r about ``ball`` (all (M, 3) / (M,), in the
    camera's frame). The ray is inside the finite cylinder on the intersection of two intervals of t: inside the
    infinite one (a quadratic in t; all t or none for a ray parallel to the axis) and between the two end planes."""
    dot = functools.partial(np.einsum, "mi,mi->m")
    dc = dot(d, ball)
    dd = dot(d, d)
    disc = dc * dc - dd * (dot(ball, ball) - r * r)
    t_ball = np.where(disc > 0.0, (dc - np.sqrt(np.maximum(disc, 0.0))) / dd, np.inf)
    da = dot(d, axis)
    ma = -dot(rod_ball, axis)  # the camera's centre, along the rod's axis from its ball's centre
    d_perp = d - da[:, None] * axis
    m_perp = -rod_ball - ma[:, None] * axis
    a, b = dot(d_perp, d_perp), 2.0 * dot(d_perp, m_perp)
    cc = dot(m_perp, m_perp) - r_rod * r_rod
    disc = b * b - 4.0 * a * cc
    s_min = np.sqrt(max(r * r - r_rod * r_rod, 0.0))
    with np.errstate(divide="ignore", invalid="ignore"):
        parallel = a < 1e-18
        root = np.sqrt(np.maximum(disc, 0.0))
        t1 = np.where(parallel, np.where(cc < 0.0, -np.inf, np.inf), (-b - root) / (2.0 * a))
        t2 = np.where(parallel, np.where(cc < 0.0, np.inf, -np.inf), (-b + root) / (2.0 * a))
        t1 = np.where(~parallel & (disc < 0.0), np.inf, t1)
        ta, tb = (s_min - ma) / da, (length - ma) / da
        between = (ma >= s_min) & (ma <= length)  # a ray across the axis (da = 0) stays at s = ma
        lo = np.where(da != 0.0, np.minimum(ta, tb), np.where(between, -np.inf, np.inf))
        hi = np.where(da != 0.0, np.maximum(ta, tb), np.where(between, np.inf, -np.inf))
    t_in = np.maximum(np.maximum(t1, lo), 0.0)
    return (t_in < np.minimum(t2, hi)) & (t_in < t_ball)
