"""Motion feed-forward (MFF), paper Sec. 2, Eq. (1)-(3) (no rclpy).

The camera rides on the hand, so a still marker moves in Σ_C when the arm moves. With the hand's
geometric Jacobian in Σ_W, w_J_c = [J_P; J_O] (6x7, LOCAL_WORLD_ALIGNED), ᶜR_W = w_R_c.T and the marker
pose ᶜψ_M = [ᶜr_M, ᶜε_M] (η >= 0)::

    J_M(q, ᶜψ_M) = [ -ᶜR_W J_P + ᶜR_W S(ʷR_C ᶜr_M) J_O ;  -½ (η I - S(ε)) ᶜR_W J_O ]    # Eq. (1)
    ᶜψ̇_M = J_M q̇                      (the target's own motion J_N ʷφ̇_M is ignored)     # Eq. (2)
    ᶜψ̂_M(t+Δt) = ᶜψ̂_M(t) + J_M(q(t), ᶜψ̂_M(t)) q̇(t) Δt                                    # Eq. (3)

Beyond the paper (``mff: hand_target``): Eq. (1) in full, ᶜψ̇_M = J_M q̇ + J_N ʷφ̇_M, with the target's own
twist ʷφ̇_M = [ʷṙ_M; ʷω_M] (Σ_W; linear velocity of Σ_M's origin) estimated by ``target_motion``::

    J_N(q, ᶜψ_M) = [ ᶜR_W , 0 ;  0 , ½ (η I - S(ε)) ᶜR_W ]                                  # Eq. (1), J_N

(ᶜr_M = ᶜR_W (ʷr_M - ʷr_C) moves with ᶜR_W ʷṙ_M; a spatial angular velocity ᶜω = ᶜR_W ʷω_M of ᶜR_M gives
ε̇ = ½ (η I - S(ε)) ᶜω, the mirror of the hand's -½ (η I - S(ε)) ᶜω_C.) ``mff: hand`` is Eq. (2)-(3) as
printed; ``mff: off`` no shift at all.

Choice (the paper does not say): **every individual is shifted with its own J_M(q, ψ_i)**, not the
elite's. J_M depends on ψ only through ᶜr_M and (η, ε), and q̇ enters only through the camera twist,
so with ᶜv = ᶜR_W J_P q̇ and ᶜω = ᶜR_W J_O q̇ (computed once per frame)::

    ᶜṙ_i = -ᶜv + ᶜr_i × ᶜω ,   ε̇_i = -½ (η_i I - S(ε_i)) ᶜω

which is exactly J_M(q, ψ_i) q̇ (the unit tests check it against the explicit 6x7 J_M of ``j_m`` and
against a numerical derivative of ᶜψ_M(q) through Pinocchio's kinematics) at O(N) cost: an individual
that is off by a few centimetres is moved the way its own hypothesis would move, so the population's
shape is kept under rotation of the camera instead of being dragged rigidly. After the shift ε is
scaled back into the unit ball (η stays real and >= 0).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .model import cross, eta_of, project_to_unit_ball
from .params import MFF_VELOCITIES


def skew(a: np.ndarray) -> np.ndarray:
    """S(a) (..., 3, 3) with S(a) b = a × b."""
    a = np.asarray(a, dtype=float)
    S = np.zeros(a.shape[:-1] + (3, 3))
    S[..., 0, 1], S[..., 0, 2] = -a[..., 2], a[..., 1]
    S[..., 1, 0], S[..., 1, 2] = a[..., 2], -a[..., 0]
    S[..., 2, 0], S[..., 2, 1] = -a[..., 1], a[..., 0]
    return S


@dataclass(frozen=True)
class Motion:
    """What Eq. (3) needs for one frame interval: the hand's orientation ʷR_C and Jacobian ʷJ_C at q(t),
    the joint velocity q̇(t) [rad/s] and Δt [s] (the stamp difference of the two frames); optionally the
    target's own twist ʷφ̇_M = [ʷṙ_M; ʷω_M] (Σ_W) for the J_N term (``None``: Eq. (2), the paper)."""

    w_R_c: np.ndarray
    w_J_c: np.ndarray
    q_dot: np.ndarray
    dt: float
    w_twist_m: np.ndarray | None = None

    def __post_init__(self):
        R = np.asarray(self.w_R_c, float)
        J = np.asarray(self.w_J_c, float)
        qd = np.asarray(self.q_dot, float)
        if R.shape != (3, 3) or J.shape[0] != 6 or J.ndim != 2 or qd.shape != (J.shape[1],):
            raise ValueError(
                f"Motion: expected w_R_c (3,3), w_J_c (6,n), q_dot (n,), got {R.shape}, {J.shape}, {qd.shape}"
            )
        if not (np.all(np.isfinite(R)) and np.all(np.isfinite(J)) and np.all(np.isfinite(qd))):
            raise ValueError("Motion: w_R_c, w_J_c and q_dot must be finite")
        if not (np.isfinite(self.dt) and self.dt >= 0.0):
            raise ValueError(f"Motion: dt must be a finite number >= 0, got {self.dt}")
        if self.w_twist_m is not None:
            tw = np.asarray(self.w_twist_m, float)
            if tw.shape != (6,) or not np.all(np.isfinite(tw)):
                raise ValueError(f"Motion: w_twist_m must be 6 finite values, got {tw.tolist()}")

    def with_target(self, w_twist_m: np.ndarray | None) -> Motion:
        """The same hand motion plus the target's twist (J_N term)."""
        return Motion(self.w_R_c, self.w_J_c, self.q_dot, self.dt, w_twist_m)


def camera_twist(w_R_c: np.ndarray, w_J_c: np.ndarray, q_dot: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(ᶜv, ᶜω): the hand's linear and angular velocity expressed in Σ_C."""
    c_R_w = np.asarray(w_R_c, float).T
    w_twist = np.asarray(w_J_c, float) @ np.asarray(q_dot, float)
    return c_R_w @ w_twist[:3], c_R_w @ w_twist[3:]


def j_m(w_R_c: np.ndarray, w_J_c: np.ndarray, psi: np.ndarray) -> np.ndarray:
    """The explicit J_M(q, ψ_i) (N, 6, n_joints) of Eq. (1) for a population ψ (N, 6)."""
    psi = np.atleast_2d(np.asarray(psi, float))
    w_R_c = np.asarray(w_R_c, float)
    c_R_w = w_R_c.T
    J_P, J_O = np.asarray(w_J_c, float)[:3], np.asarray(w_J_c, float)[3:]
    c_r_m, eps = psi[:, :3], psi[:, 3:]
    eta = eta_of(eps)
    w_r = c_r_m @ w_R_c.T  # ʷR_C ᶜr_M, (N, 3)
    top = -(c_R_w @ J_P)[None] + np.einsum("ij,njk,kl->nil", c_R_w, skew(w_r), J_O)  # Eq. (1), rows 1-3
    G = eta[:, None, None] * np.eye(3)[None] - skew(eps)
    bottom = -0.5 * np.einsum("nij,jk,kl->nil", G, c_R_w, J_O)  # Eq. (1), rows 4-6
    return np.concatenate([top, bottom], axis=1)


def psi_rate(psi: np.ndarray, c_v: np.ndarray, c_w: np.ndarray) -> np.ndarray:
    """ᶜψ̇_M = J_M(q, ψ_i) q̇ (N, 6) for each individual, from the camera twist (ᶜv, ᶜω).  # Eq. (2)"""
    psi = np.atleast_2d(np.asarray(psi, float))
    r, eps = psi[:, :3], psi[:, 3:]
    eta = eta_of(eps)[:, None]
    r_dot = -c_v[None, :] + cross(r, c_w[None, :])
    eps_dot = -0.5 * (eta * c_w[None, :] - cross(eps, c_w[None, :]))
    return np.concatenate([r_dot, eps_dot], axis=1)


def j_n(w_R_c: np.ndarray, psi: np.ndarray) -> np.ndarray:
    """The explicit J_N(q, ψ_i) (N, 6, 6) of Eq. (1): ᶜψ̇_M from the target's twist [ʷṙ_M; ʷω_M]."""
    psi = np.atleast_2d(np.asarray(psi, float))
    c_R_w = np.asarray(w_R_c, float).T
    eps = psi[:, 3:]
    G = eta_of(eps)[:, None, None] * np.eye(3)[None] - skew(eps)
    out = np.zeros((psi.shape[0], 6, 6))
    out[:, :3, :3] = c_R_w  # Eq. (1), J_N rows 1-3
    out[:, 3:, 3:] = 0.5 * G @ c_R_w  # Eq. (1), J_N rows 4-6
    return out


def target_psi_rate(psi: np.ndarray, w_R_c: np.ndarray, w_twist_m: np.ndarray) -> np.ndarray:
    """J_N(q, ψ_i) ʷφ̇_M (N, 6) for each individual, without forming J_N.  # Eq. (1), J_N term"""
    psi = np.atleast_2d(np.asarray(psi, float))
    c_R_w = np.asarray(w_R_c, float).T
    tw = np.asarray(w_twist_m, float)
    c_v_m, c_w_m = c_R_w @ tw[:3], c_R_w @ tw[3:]
    eps = psi[:, 3:]
    eta = eta_of(eps)[:, None]
    r_dot = np.broadcast_to(c_v_m, (psi.shape[0], 3))
    eps_dot = 0.5 * (eta * c_w_m[None, :] - cross(eps, c_w_m[None, :]))
    return np.concatenate([r_dot, eps_dot], axis=1)


def shift(psi: np.ndarray, motion: Motion) -> np.ndarray:
    """Move every individual by its own J_M(q, ψ_i) q̇ Δt (+ J_N ʷφ̇_M Δt with a target twist) and keep ε in
    the unit ball.  # Eq. (3)"""
    c_v, c_w = camera_twist(motion.w_R_c, motion.w_J_c, motion.q_dot)
    rate = psi_rate(psi, c_v, c_w)
    if motion.w_twist_m is not None:
        rate = rate + target_psi_rate(psi, motion.w_R_c, motion.w_twist_m)  # Eq. (1), J_N ʷφ̇_M
    out = np.atleast_2d(np.asarray(psi, float)) + rate * motion.dt
    out[:, 3:] = project_to_unit_ball(out[:, 3:])
    return out


def motion_between(
    kinematics, previous, current, dt: float, mode: str = "previous", max_dt: float = 0.2
) -> tuple[Motion | None, str]:
    """The ``Motion`` for the interval between two frames, or (None, why not).

    ``previous`` / ``current``: the frame joint states (objects with ``q`` and ``q_dot``) stamped at the
    previous and the current pair, or None when missing; ``kinematics``: a
    ``vs_interfaces.kinematics.ArmKinematics``. ``mode`` "previous": q(t_{k-1}), q̇(t_{k-1}) (Eq. (3) as
    printed; needs only ``previous``); "mean": q̇ = (q(t_k) - q(t_{k-1})) / Δt with J_M at q(t_{k-1}) (the
    exact mean joint velocity of the interval; needs both)."""
    if mode not in MFF_VELOCITIES:
        raise ValueError(f"mode must be one of {MFF_VELOCITIES}, got {mode!r}")
    if not (np.isfinite(dt) and dt > 0.0):
        return None, f"frame interval {dt:.6g} s is not positive"
    if dt > max_dt:
        return None, f"frame interval {dt * 1e3:.1f} ms exceeds mff_max_dt {max_dt * 1e3:.1f} ms"
    if previous is None:
        return None, "no frame joint state stamped at the previous pair"
    if mode == "mean" and current is None:
        return None, "no frame joint state stamped at this pair"
    q = np.asarray(previous.q, float)
    q_dot = np.asarray(previous.q_dot, float) if mode == "previous" else (np.asarray(current.q, float) - q) / dt
    return Motion(kinematics.w_T_c(q).rotation, kinematics.w_J_c(q), q_dot, dt), ""
