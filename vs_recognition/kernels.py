"""Compiled loops of the fitness (numba, no rclpy), where a loop over rows or pixels replaces some hundred
numpy calls on small arrays (the per-call cost of numpy, not the arithmetic, was the cost). Each computes the
same as the vectorised formulation it replaces, with the same operations in the same order (so the same
result, bit for bit):

* ``score_lut``: the score table look-up of every pixel of an RGB image or crop (``Fitness.score_maps``);
* ``rod_cover``: which inner sample points of each (camera, individual, ball) one of the marker's rods
  covers (``Fitness.rod_cover``, ``self_occlusion="balls_rods"``): per (camera, individual, ball k, rod j)
  the 2-D reach test of the rod's image segment against k's inner region (its own rod only where the camera
  can see it leave the ball, another ball's rod only where part of it is nearer than k's tangent points);
  for a ball's own rod the inner points within the angular window about the rod's direction in the
  pattern's frame, for another ball's rod every inner point; of these, the points within the rod image's
  half-width of its line; and for those the exact ray test ``model.rod_before_ball`` (float64, the same
  operations as the numpy function).

Compiled on first use and cached beside this file (``cache=True``): a process that finds the cache loads it.
"""

from __future__ import annotations

import math

import numba
import numpy as np

_PI = np.pi
_TWO_PI = 2.0 * np.pi


@numba.njit(cache=True, inline="always")
def _nmin(a: float, b: float) -> float:
    """np.minimum of two floats (a NaN wins)."""
    if a != a or b != b:
        return math.nan
    return a if a < b else b


@numba.njit(cache=True, inline="always")
def _nmax(a: float, b: float) -> float:
    """np.maximum of two floats (a NaN wins)."""
    if a != a or b != b:
        return math.nan
    return a if a > b else b


@numba.njit(cache=True, inline="always")
def _wrap(angle: float) -> float:
    """Angles to [-π, π): (angle + π) mod 2π - π (a float ``%`` takes the divisor's sign, as numpy's)."""
    return (angle + _PI) % _TWO_PI - _PI


@numba.njit(cache=True, inline="always")
def _search_left(a: np.ndarray, x: float) -> int:
    """np.searchsorted(a, x) (side "left"): the first index whose value is not below x."""
    lo, hi = 0, a.shape[0]
    while lo < hi:
        mid = (lo + hi) >> 1
        if a[mid] < x:
            lo = mid + 1
        else:
            hi = mid
    return lo


# any strides (crops, subsampled images), read-only or not (a message's buffer is read-only: a writable image
# is taken as read-only, one signature serves both)
_IMAGE = numba.types.Array(numba.types.uint8, 3, "A", readonly=True)
_LUT = numba.types.Array(numba.types.uint32, 1, "C")


@numba.njit(numba.types.uint32[:, ::1](_IMAGE, _LUT, numba.types.int64), cache=True)
def score_lut(image: np.ndarray, lut: np.ndarray, bits: int) -> np.ndarray:
    """(h, w) uint32: ``lut`` at each pixel's colour quantised to ``bits`` per channel, index
    (r >> (8 - bits)) << 2 bits | (g >> (8 - bits)) << bits | b >> (8 - bits) (``Fitness.score_maps``)."""
    h, w = image.shape[0], image.shape[1]
    shift = 8 - bits
    out = np.empty((h, w), dtype=np.uint32)
    for y in range(h):
        for x in range(w):
            r = np.int64(image[y, x, 0]) >> shift
            g = np.int64(image[y, x, 1]) >> shift
            b = np.int64(image[y, x, 2]) >> shift
            out[y, x] = lut[(r << (2 * bits)) | (g << bits) | b]
    return out


@numba.njit(cache=True)
def _rod_before_ball(qx, qy, bx, by, bz, rx, ry, rz, ax, ay, az, length, r, r_rod, s_min) -> bool:
    """``model.rod_before_ball`` for one ray (qx, qy, 1): the same operations in the same order."""
    dc = (qx * bx + qy * by) + bz
    dd = (qx * qx + qy * qy) + 1.0
    disc = dc * dc - dd * (((bx * bx + by * by) + bz * bz) - r * r)
    t_ball = (dc - math.sqrt(_nmax(disc, 0.0))) / dd if disc > 0.0 else math.inf
    da = (qx * ax + qy * ay) + az
    ma = -((rx * ax + ry * ay) + rz * az)
    px, py, pz = qx - da * ax, qy - da * ay, 1.0 - da * az
    mx, my, mz = -rx - ma * ax, -ry - ma * ay, -rz - ma * az
    a = (px * px + py * py) + pz * pz
    b = 2.0 * ((px * mx + py * my) + pz * mz)
    cc = ((mx * mx + my * my) + mz * mz) - r_rod * r_rod
    disc = b * b - 4.0 * a * cc
    root = math.sqrt(_nmax(disc, 0.0))
    if a < 1e-18:  # parallel to the axis: inside the infinite cylinder for all t or none
        t1 = -math.inf if cc < 0.0 else math.inf
        t2 = math.inf if cc < 0.0 else -math.inf
    else:
        t1 = (-b - root) / (2.0 * a)
        t2 = (-b + root) / (2.0 * a)
        if disc < 0.0:
            t1 = math.inf
    if da != 0.0:
        ta, tb = (s_min - ma) / da, (length - ma) / da
        lo, hi = _nmin(ta, tb), _nmax(ta, tb)
    else:
        between = (ma >= s_min) and (ma <= length)
        lo, hi = (-math.inf, math.inf) if between else (math.inf, -math.inf)
    t_in = _nmax(_nmax(t1, lo), 0.0)
    return (t_in < _nmin(t2, hi)) and (t_in < t_ball)


@numba.njit(cache=True)
def rod_cover(
    xn,
    yn,
    m00,
    m01,
    m11,
    dist,
    rad,
    ex,
    ey,
    hx,
    hy,
    half_width,
    visible,
    nearest,
    centre,
    axis,
    length,
    radius,
    rod_radius,
    inner_lo,
    inner_hi,
    pattern_u,
    pattern_v,
    order,
    angles,
):
    """(2, 3, N, n_inner) bool: the inner points of (camera, ball k, individual) a rod covers (ball before
    individual, the layout of the fitness's reads), and (2, N, 3) their count per (camera, individual, ball).
    ``xn`` .. ``dist``: the ``Projection``'s (2, N, 3) arrays; ``rad``: ``Fitness._silhouette_bound``;
    ``ex`` .. ``length``: the ``RodImages``' arrays; ``inner_lo``, ``inner_hi``: ``inner_radii``;
    ``pattern_u``, ``pattern_v``: the inner points of the unit pattern; ``order``, ``angles``: the inner points
    sorted by angle and their angles."""
    n_cam, n_ind, n_ball = xn.shape
    ni = order.shape[0]
    covered = np.zeros((n_cam, n_ball, n_ind, ni), dtype=np.bool_)
    count = np.zeros((n_cam, n_ind, n_ball), dtype=np.int64)
    r2 = radius**2
    s_min = math.sqrt(_nmax(radius * radius - rod_radius * rod_radius, 0.0))
    lo_radius = max(inner_lo, 1e-6)
    for c in range(n_cam):
        for n in range(n_ind):
            for j in range(n_ball):  # rod j: its image from E_j to H
                sx = hx[c, n, j] - ex[c, n, j]
                sy = hy[c, n, j] - ey[c, n, j]
                seg = _nmax(sx * sx + sy * sy, 1e-18)
                for k in range(n_ball):  # ball k
                    dx = xn[c, n, k] - ex[c, n, j]
                    dy = yn[c, n, k] - ey[c, n, j]
                    t = (dx * sx + dy * sy) / seg
                    t = _nmin(_nmax(t, 0.0), 1.0)
                    px, py = dx - t * sx, dy - t * sy
                    reach = rad[c, n, k] * inner_hi + half_width[c, n, j]
                    if k == j:
                        if not visible[c, n, j]:
                            continue
                    else:
                        tangent = math.sqrt(_nmax(dist[c, n, k] ** 2 - r2, 0.0))
                        if not nearest[c, n, j] < tangent:
                            continue
                    if not (px * px + py * py < reach * reach):
                        continue
                    a, b, d = m00[c, n, k], m01[c, n, k], m11[c, n, k]
                    x0, y0 = xn[c, n, k], yn[c, n, k]
                    if k == j:  # the angular window of its own rod (``Fitness.rod_cover``)
                        det = a * d - b * b
                        ux0, uy0 = ex[c, n, k] - x0, ey[c, n, k] - y0
                        ex_, ey_ = (d * ux0 - b * uy0) / det, (a * uy0 - b * ux0) / det
                        ux0, uy0 = hx[c, n, k] - x0, hy[c, n, k] - y0
                        hx_, hy_ = (d * ux0 - b * uy0) / det, (a * uy0 - b * ux0) / det
                        ux, uy = hx_ - ex_, hy_ - ey_
                        seg_len = _nmax(math.hypot(ux, uy), 1e-12)
                        lam_min = 0.5 * (a + d) - math.sqrt(0.25 * (a - d) ** 2 + b * b)
                        hw = half_width[c, n, k] / _nmax(lam_min, 1e-12)
                        offset = abs(ex_ * uy - ey_ * ux) / seg_len
                        wreach = (offset + hw) / lo_radius
                        wide = (wreach >= 1.0) or (seg_len < hw)
                        half = _PI if wide else math.asin(_nmin(wreach, 1.0))
                        theta = math.atan2(uy, ux)
                        lo = _search_left(angles, _wrap(theta - half))
                        hi = _search_left(angles, _wrap(theta + half))
                        n_cand = ni if wide else (hi - lo) % ni
                    else:  # another ball's rod: every inner point
                        lo = 0
                        n_cand = ni
                    rex, rey = ex[c, n, j], ey[c, n, j]
                    band = half_width[c, n, j] * math.sqrt(seg)
                    bx, by, bz = centre[c, n, k, 0], centre[c, n, k, 1], centre[c, n, k, 2]
                    rx, ry, rz = centre[c, n, j, 0], centre[c, n, j, 1], centre[c, n, j, 2]
                    ax, ay, az = axis[n, j, 0], axis[n, j, 1], axis[n, j, 2]
                    for s in range(n_cand):
                        col = order[(lo + s) % ni] if k == j else s
                        pu, pv = np.float64(pattern_u[col]), np.float64(pattern_v[col])
                        qx = x0 + a * pu + b * pv
                        qy = y0 + b * pu + d * pv
                        across = (qx - rex) * sy - (qy - rey) * sx
                        if not abs(across) < band:
                            continue
                        if covered[c, k, n, col]:
                            continue
                        if _rod_before_ball(
                            qx, qy, bx, by, bz, rx, ry, rz, ax, ay, az, length[n, j], radius, rod_radius, s_min
                        ):
                            covered[c, k, n, col] = True
                            count[c, n, k] += 1
    return covered, count
