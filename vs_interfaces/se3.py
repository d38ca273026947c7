"""SE(3) and unit-quaternion helpers of the suite, on top of Pinocchio (no rclpy).

The paper writes a pose as ψ = [x, y, z, ε1, ε2, ε3]: a position plus the vector part ε of a unit
quaternion (η, ε) with η = sqrt(1 - |ε|²) >= 0 (Sec. 2). These functions convert between ψ, Pinocchio's
``pin.SE3`` and 4x4 homogeneous matrices, and validate their input: a non-finite value or an ε outside the
unit ball raises ``ValueError`` naming the offending field.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike


def _finite(name: str, a: ArrayLike) -> np.ndarray:
    arr = np.asarray(a, dtype=float)
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} is not finite: {arr.tolist()}")
    return arr


def quat_xyzw_to_se3(position: ArrayLike, quat_xyzw: ArrayLike, *, name: str = "pose", tol: float = 1e-3) -> pin.SE3:
    """Position + quaternion (x, y, z, w) -> ``pin.SE3``; the quaternion must be unit within ``tol``
    (it is then renormalised)."""
    p = _finite(f"{name}.position", position).reshape(3)
    q = _finite(f"{name}.orientation", quat_xyzw).reshape(4)
    n = float(np.linalg.norm(q))
    if abs(n - 1.0) > tol:
        raise ValueError(f"{name}.orientation is not a unit quaternion (norm {n:.6g}): {q.tolist()}")
    return pin.XYZQUATToSE3(np.concatenate([p, q / n]))


def se3_to_quat_xyzw(T: pin.SE3) -> tuple[np.ndarray, np.ndarray]:
    """``pin.SE3`` -> (position, quaternion (x, y, z, w) with w >= 0)."""
    xyzq = pin.SE3ToXYZQUAT(T)
    q = np.array(xyzq[3:7])
    if q[3] < 0.0:
        q = -q
    return np.array(xyzq[:3]), q


def psi_to_se3(psi: ArrayLike, *, name: str = "psi") -> pin.SE3:
    """ψ = [x, y, z, ε1, ε2, ε3] -> ``pin.SE3`` with η = sqrt(1 - |ε|²)."""
    v = _finite(name, psi).reshape(6)
    eps = v[3:]
    s = float(eps @ eps)
    if s > 1.0 + 1e-12:
        raise ValueError(f"{name}: |ε| = {np.sqrt(s):.6g} > 1 is not the vector part of a unit quaternion")
    eta = np.sqrt(max(0.0, 1.0 - s))
    return pin.XYZQUATToSE3(np.concatenate([v[:3], eps, [eta]]))


def se3_to_psi(T: pin.SE3) -> np.ndarray:
    """``pin.SE3`` -> ψ = [x, y, z, ε1, ε2, ε3], choosing the quaternion sign with η >= 0."""
    p, q = se3_to_quat_xyzw(T)
    return np.concatenate([p, q[:3]])


def as_se3(T: pin.SE3 | ArrayLike) -> pin.SE3:
    """Accept a ``pin.SE3`` or a 4x4 homogeneous matrix."""
    if isinstance(T, pin.SE3):
        return T
    M = np.asarray(T, dtype=float)
    if M.shape != (4, 4):
        raise ValueError(f"expected a 4x4 homogeneous matrix, got shape {M.shape}")
    return pin.SE3(M[:3, :3].copy(), M[:3, 3].copy())
