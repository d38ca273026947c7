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


@numba.njit(cache=True)
def ball_occlusion(xn, yn, m00, m01, m11, dist, rad, inner_hi, pattern_u, pattern_v, n_samples, covered, count):
    """The rows (camera, individual, ball k) where a nearer ball j hides some of k's inner points, and their
    channels (``Fitness.hidden``): per row, in the order of its key (camera, individual, ball), (S,) int8 with
    k everywhere, ``ROD`` (3) where ``covered`` says a rod covers an inner point, then j wherever an inner point
    lies inside j's ellipse (|M_j⁻¹ (q - centre_j)| < 1), the farther occluder first so that the nearer is
    written last (equal distances: the lower j first). ``xn`` .. ``dist``, ``rad``: the (2, N, 3) arrays;
    ``covered``: ``rod_cover``'s (2, 3, N, n_inner), or (0, 0, 0, 0) for none; ``count``: the (2, N, 3) covered
    counts, updated in place for the rows found (the inner points that read ``ROD`` in the end).

    Returns (rc, rn, rk, channels). The same operations in the same order as the numpy formulation it
    replaces (bit for bit)."""
    n_cam, n_ind, n_ball = xn.shape
    ni = pattern_u.shape[0]
    rods = covered.shape[0] > 0
    rows = 0
    hides = np.zeros((n_cam, n_ind, n_ball, n_ball), dtype=np.bool_)  # [c, n, k, j]: j nearer, overlapping
    for c in range(n_cam):
        for n in range(n_ind):
            for k in range(n_ball):
                any_j = False
                for j in range(n_ball):
                    dx = xn[c, n, k] - xn[c, n, j]
                    dy = yn[c, n, k] - yn[c, n, j]
                    reach = rad[c, n, k] * inner_hi + rad[c, n, j]
                    if dist[c, n, j] < dist[c, n, k] and dx * dx + dy * dy < reach * reach:
                        hides[c, n, k, j] = True
                        any_j = True
                if any_j:
                    rows += 1
    rc = np.empty(rows, dtype=np.int64)
    rn = np.empty(rows, dtype=np.int64)
    rk = np.empty(rows, dtype=np.int64)
    channels = np.empty((rows, n_samples), dtype=np.int8)
    r = 0
    for c in range(n_cam):
        for n in range(n_ind):
            for k in range(n_ball):
                n_occ = 0
                occ = np.empty(n_ball, dtype=np.int64)
                for j in range(n_ball):
                    if hides[c, n, k, j]:
                        occ[n_occ] = j
                        n_occ += 1
                if n_occ == 0:
                    continue
                # the farther occluder first (a stable sort by distance, descending)
                for i in range(1, n_occ):
                    a = occ[i]
                    m = i - 1
                    while m >= 0 and dist[c, n, occ[m]] < dist[c, n, a]:
                        occ[m + 1] = occ[m]
                        m -= 1
                    occ[m + 1] = a
                rc[r], rn[r], rk[r] = c, n, k
                ch = channels[r]
                ch[:] = k
                if rods:
                    for s in range(ni):
                        if covered[c, k, n, s]:
                            ch[s] = 3
                ka, kb, kd = m00[c, n, k], m01[c, n, k], m11[c, n, k]
                for i in range(n_occ):
                    j = occ[i]
                    x0, y0 = xn[c, n, j], yn[c, n, j]
                    a, b, d = m00[c, n, j], m01[c, n, j], m11[c, n, j]
                    det = a * d - b * b
                    for s in range(ni):
                        pu, pv = np.float64(pattern_u[s]), np.float64(pattern_v[s])
                        qx = xn[c, n, k] + ka * pu + kb * pv - x0
                        qy = yn[c, n, k] + kb * pu + kd * pv - y0
                        px = (d * qx - b * qy) / det
                        py = (a * qy - b * qx) / det
                        if px * px + py * py < 1.0:
                            ch[s] = j
                m_rod = 0
                for s in range(ni):
                    if ch[s] == 3:
                        m_rod += 1
                count[c, n, k] = m_rod
                r += 1
    return rc, rn, rk, channels


@numba.njit(cache=True, inline="always")
def _norm3(x: float, y: float, z: float) -> float:
    """``np.linalg.norm`` of a 3-vector along a contiguous axis: the squares summed in order."""
    return math.sqrt((x * x + y * y) + z * z)


@numba.njit(cache=True, inline="always")
def _einsum_dot3(a0: float, a1: float, a2: float, b0: float, b1: float, b2: float) -> float:
    """``np.einsum("...i,...i->...")`` of two 3-vectors: numpy's two-lane loop adds the products as
    (a0 b0 + a2 b2) + a1 b1."""
    return (a0 * b0 + a2 * b2) + a1 * b1


@numba.njit(cache=True)
def project_population(psi, m_p_balls, fx, fy, cx, cy, half_b, radius, min_depth, ellipse, rods, rod_radius):
    """``model.project_model`` for a population ψ (N, 6): the (2, N, 3) arrays u, v, xn, yn, m00, m01, m11,
    dist, the (N, 3) ru, rv, z, and (with ``rods``) ``model.rod_images``' arrays (ex, ey, hx, hy, half_width,
    visible, centre, hub, nearest, axis, length; empty without). The same operations in the same order as the
    numpy functions (bit for bit)."""
    n_ind = psi.shape[0]
    nb = m_p_balls.shape[0]
    shape = (2, n_ind, nb)
    u, v = np.empty(shape), np.empty(shape)
    xn, yn = np.empty(shape), np.empty(shape)
    m00, m01, m11 = np.empty(shape), np.empty(shape), np.empty(shape)
    dist = np.empty(shape)
    ru, rv, zs = np.empty((n_ind, nb)), np.empty((n_ind, nb)), np.empty((n_ind, nb))
    nr = n_ind if rods else 0
    ex, ey = np.empty((2, nr, nb)), np.empty((2, nr, nb))
    hx, hy = np.empty((2, nr, nb)), np.empty((2, nr, nb))
    half_width = np.empty((2, nr, nb))
    visible = np.empty((2, nr, nb), dtype=np.bool_)
    centre = np.empty((2, nr, nb, 3))
    hub_c = np.empty((2, nr, 3))
    nearest = np.empty((2, nr, nb))
    axis = np.empty((nr, nb, 3))
    length = np.empty((nr, nb))
    o_x = (-half_b, half_b)
    r2 = radius * radius
    fxr, fyr = fx * radius, fy * radius
    margin = -rod_radius / radius - 0.02
    c_p = np.empty((nb, 3))
    for n in range(n_ind):
        x, y, z = psi[n, 3], psi[n, 4], psi[n, 5]  # ε
        dot = _einsum_dot3(x, y, z, x, y, z)
        eta = math.sqrt(_nmin(_nmax(1.0 - dot, 0.0), 1.0))
        R = np.empty((3, 3))
        R[0, 0] = 1.0 - 2.0 * (y * y + z * z)
        R[1, 1] = 1.0 - 2.0 * (x * x + z * z)
        R[2, 2] = 1.0 - 2.0 * (x * x + y * y)
        R[0, 1] = 2.0 * (x * y - eta * z)
        R[1, 0] = 2.0 * (x * y + eta * z)
        R[0, 2] = 2.0 * (x * z + eta * y)
        R[2, 0] = 2.0 * (x * z - eta * y)
        R[1, 2] = 2.0 * (y * z - eta * x)
        R[2, 1] = 2.0 * (y * z + eta * x)
        for k in range(nb):  # ᶜp_k = ᶜr_M + ᶜR_M ᵐp_k
            for i in range(3):
                s = R[i, 0] * m_p_balls[k, 0] + R[i, 1] * m_p_balls[k, 1] + R[i, 2] * m_p_balls[k, 2]
                c_p[k, i] = psi[n, i] + s
        for k in range(nb):
            zk = _nmax(c_p[k, 2], min_depth)
            inv_z = 1.0 / zk
            zs[n, k] = zk
            ru[n, k] = fxr * inv_z
            rv[n, k] = fyr * inv_z
            for c in range(2):
                xc = c_p[k, 0] + half_b if c == 0 else c_p[k, 0] - half_b
                yc = c_p[k, 1]
                u[c, n, k] = xc * (fx * inv_z) + cx
                v[c, n, k] = yc * (fy * inv_z) + cy
                dist[c, n, k] = math.sqrt(xc * xc + yc * yc + zk * zk)
                if not ellipse:
                    iz = 1.0 / zk
                    kk = radius * iz
                    xn[c, n, k], yn[c, n, k] = xc * iz, yc * iz
                    m00[c, n, k], m01[c, n, k], m11[c, n, k] = kk, 0.0, kk
                    continue
                rho2 = xc * xc + yc * yc
                d2 = rho2 + zk * zk
                sin2_a = _nmin(r2 / d2, 0.99)
                cos2_t = zk * zk / d2
                den = _nmax(cos2_t - sin2_a, 1e-6)
                sin_a, cos_a = math.sqrt(sin2_a), math.sqrt(1.0 - sin2_a)
                a_rad = sin_a * cos_a / den
                b_tan = sin_a / math.sqrt(den)
                rho = math.sqrt(rho2)
                inv_rho = 1.0 / _nmax(rho, 1e-12)
                er_x = xc * inv_rho if rho > 1e-12 else 1.0
                er_y = yc * inv_rho if rho > 1e-12 else 0.0
                cen = math.sqrt(cos2_t * (1.0 - cos2_t)) / den
                diff = a_rad - b_tan
                xn[c, n, k], yn[c, n, k] = cen * er_x, cen * er_y
                m00[c, n, k] = b_tan + diff * er_x * er_x
                m01[c, n, k] = diff * er_x * er_y
                m11[c, n, k] = b_tan + diff * er_y * er_y
        if not rods:
            continue
        hx0, hy0, hz0 = psi[n, 0], psi[n, 1], psi[n, 2]
        hz = _nmax(hz0, min_depth)
        for c in range(2):
            hub_c[c, n, 0], hub_c[c, n, 1], hub_c[c, n, 2] = hx0 - o_x[c], hy0, hz0
        for k in range(nb):
            tx, ty, tz = hx0 - c_p[k, 0], hy0 - c_p[k, 1], hz0 - c_p[k, 2]
            ln = _norm3(tx, ty, tz)
            length[n, k] = ln
            lm = _nmax(ln, 1e-12)
            ax, ay, az = tx / lm, ty / lm, tz / lm
            axis[n, k, 0], axis[n, k, 1], axis[n, k, 2] = ax, ay, az
            e0, e1, e2 = c_p[k, 0] + radius * ax, c_p[k, 1] + radius * ay, c_p[k, 2] + radius * az
            ez = _nmax(e2, min_depth)
            for c in range(2):
                oc = o_x[c]
                # the view ray at E and the rod's axis
                vx, vy, vz = (oc if c == 0 else oc) - e0, 0.0 - e1, 0.0 - e2
                vn = _nmax(_norm3(vx, vy, vz), 1e-12)
                visible[c, n, k] = _einsum_dot3(ax, ay, az, vx, vy, vz) / vn > margin
                ex[c, n, k] = (e0 - oc) / ez
                ey[c, n, k] = e1 / ez
                hx[c, n, k] = (hx0 - oc) / hz
                hy[c, n, k] = hy0 / hz
                ecx, ecy, ecz = e0 - oc, e1 - 0.0, e2 - 0.0
                hcx, hcy, hcz = hx0 - oc, hy0 - 0.0, hz0 - 0.0
                ob_e = _norm3(ecx, ecy, ecz) / _nmax(ecz, min_depth)
                ob_h = _norm3(hcx, hcy, hcz) / _nmax(hcz, min_depth)
                half_width[c, n, k] = rod_radius / _nmin(ez, hz) * _nmax(ob_e, ob_h) * 1.02
                for i in range(3):
                    centre[c, n, k, i] = c_p[k, i] - (oc if i == 0 else 0.0)
                # distance of the origin from the segment E-H (``model._segment_distance``)
                abx, aby, abz = hcx - ecx, hcy - ecy, hcz - ecz
                num = _einsum_dot3(ecx, ecy, ecz, abx, aby, abz)
                den2 = _nmax(_einsum_dot3(abx, aby, abz, abx, aby, abz), 1e-18)
                t = _nmin(_nmax(-num / den2, 0.0), 1.0)
                px, py, pz = ecx + t * abx, ecy + t * aby, ecz + t * abz
                nearest[c, n, k] = _norm3(px, py, pz) - rod_radius
    rod_arrays = (ex, ey, hx, hy, half_width, visible, centre, hub_c, nearest, axis, length)
    return (u, v, ru, rv, zs, xn, yn, m00, m01, m11, dist), rod_arrays
