"""The safety layer between the control law and the arm (pure numpy, no rclpy).

Every function is small and returns ``(value, reason)`` — MoveIt Servo style: no hidden state. A scale of
1.0 means "nothing to do"; scales multiply the *whole* joint-velocity vector so that the hand keeps the
direction of the commanded twist.
"""

from __future__ import annotations

import numpy as np

from vs_interfaces.contract import JOINT_NAMES


def damped_pinv(J: np.ndarray, damping: float, damping_sigma: float) -> tuple[np.ndarray, np.ndarray]:
    """Damped least-squares pseudo-inverse J⁺ = Jᵀ (J Jᵀ + λ² I)⁻¹ and the singular values of J.

    λ² = damping² (1 − (σ_min / damping_sigma)²) when σ_min < damping_sigma, else 0 (the plain
    J⁺ = Jᵀ (J Jᵀ)⁻¹ of Eq. (12)); computed through the SVD, J⁺ = V diag(σ / (σ² + λ²)) Uᵀ.
    """
    U, s, Vt = np.linalg.svd(J, full_matrices=False)
    smin = s[-1]
    lam2 = 0.0
    if damping > 0.0 and damping_sigma > 0.0 and smin < damping_sigma:
        lam2 = damping**2 * (1.0 - (smin / damping_sigma) ** 2)
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = np.where(s > 1e-12, s / (s * s + lam2), 0.0)
    return (Vt.T * inv) @ U.T, s


def condition_number(s: np.ndarray) -> float:
    """σ_max / σ_min of the singular values ``s`` (inf when rank-deficient)."""
    return float(s[0] / s[-1]) if s[-1] > 1e-12 else float("inf")


def singularity_scale(kappa: float, kappa_ahead: float | None, slowdown: float, stop: float) -> tuple[float, str]:
    """Velocity scale near a singularity (MoveIt Servo's rule).

    Below ``slowdown`` nothing happens. Between ``slowdown`` and ``stop`` the command is scaled linearly from
    1 to 0, and at ``stop`` it is 0 — but only when the command moves *towards* the singularity, i.e. the
    condition number a small step ahead (``kappa_ahead``) is larger; ``kappa_ahead=None`` (unknown) is
    treated as towards. Moving away is always allowed at full speed.
    """
    if not np.isfinite(kappa):
        kappa = float("inf")
    if kappa < slowdown:
        return 1.0, ""
    if kappa_ahead is not None and kappa_ahead <= kappa:
        return 1.0, f"near a singularity (condition number {kappa:.1f}), moving away"
    if kappa >= stop:
        return 0.0, f"stopped at a singularity (condition number {kappa:.1f} >= {stop:g})"
    scale = (stop - kappa) / (stop - slowdown)
    verb = "(all but) stopped near" if scale < 1e-3 else "slowing near"
    return float(scale), f"{verb} a singularity (condition number {kappa:.1f} > {slowdown:g})"


def joint_velocity_scale(q_dot: np.ndarray, q_dot_max: np.ndarray) -> tuple[float, str]:
    """Largest scale ≤ 1 that keeps every |q̇_i| ≤ q̇_max,i (the direction of q̇ is kept)."""
    a = np.abs(q_dot)
    with np.errstate(divide="ignore"):
        ratio = np.where(a > 0.0, q_dot_max / np.maximum(a, 1e-300), np.inf)
    i = int(np.argmin(ratio))
    if ratio[i] >= 1.0:
        return 1.0, ""
    return float(ratio[i]), f"joint velocity limit of {JOINT_NAMES[i]} ({q_dot_max[i]:.2f} rad/s)"


def joint_position_scale(
    q: np.ndarray, q_dot: np.ndarray, lower: np.ndarray, upper: np.ndarray, margin: float
) -> tuple[float, str]:
    """Slow-down near the joint position limits.

    A joint inside ``margin`` of a limit and moving towards it scales the whole command by its distance to
    the limit over ``margin`` (0 at or beyond the limit); moving away from a limit is never restricted.
    """
    to_upper = (q_dot > 0.0) & (upper - q < margin)
    to_lower = (q_dot < 0.0) & (q - lower < margin)
    if not (np.any(to_upper) or np.any(to_lower)):
        return 1.0, ""
    dist = np.where(to_upper, upper - q, np.where(to_lower, q - lower, np.inf))
    i = int(np.argmin(dist))
    scale = float(np.clip(dist[i] / margin, 0.0, 1.0)) if margin > 0 else 0.0
    side = "upper" if to_upper[i] else "lower"
    verb = "stopped at" if scale == 0.0 else "slowing near"
    return scale, f"{verb} the {side} position limit of {JOINT_NAMES[i]} ({np.degrees(dist[i]):.1f} deg left)"


def twist_speed_scale(w_twist: np.ndarray, max_linear: float, max_angular: float) -> tuple[float, str]:
    """Scale ≤ 1 of the whole hand twist [v; ω] that keeps |v| ≤ max_linear and |ω| ≤ max_angular."""
    v, w = float(np.linalg.norm(w_twist[:3])), float(np.linalg.norm(w_twist[3:]))
    sv = max_linear / v if v > max_linear else 1.0
    sw = max_angular / w if w > max_angular else 1.0
    if sv >= 1.0 and sw >= 1.0:
        return 1.0, ""
    if sv <= sw:
        return sv, f"hand speed limit ({max_linear:g} m/s)"
    return sw, f"hand angular speed limit ({max_angular:g} rad/s)"


def joint_limit_avoidance(
    q: np.ndarray, lower: np.ndarray, upper: np.ndarray, activation: float, gain: float
) -> np.ndarray:
    """Secondary-task joint velocity pushing joints back from their limits.

    With s_i = (q_i − mid_i) / half_range_i and e_i = max(0, |s_i| − a) / (1 − a) (0 in the central band
    |s_i| ≤ a, so the arm does not drift at the goal; 1 at the limit), q̇₀_i = −gain · e_i · sign(s_i):
    the descent direction of H = ½ Σ e_i² in normalised joint coordinates. Projected into the null space
    of J by the caller, it moves the redundant 7th DoF only and leaves the hand's twist unchanged.
    """
    mid = 0.5 * (upper + lower)
    half = 0.5 * (upper - lower)
    s = (q - mid) / half
    excess = np.maximum(np.abs(s) - activation, 0.0) / max(1.0 - activation, 1e-9)
    return np.asarray(-gain * excess * np.sign(s), dtype=float)
