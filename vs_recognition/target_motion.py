"""Target-motion estimation: the marker's own twist ʷφ̇_M = [ʷṙ_M; ʷω_M] in Σ_W (no rclpy).

The paper's MFF (Eq. 2) drops the term J_N ʷφ̇_M of Eq. (1) because it does not know the target's motion.
This module estimates it from the recogniser's own output, never from ground truth:

    ʷT̂_M,k = ʷT_C(q_k) ᶜT̂_M,k          (Pinocchio FK of the frame joint state stamped at frame k)

filtered by a **constant-velocity Kalman filter on position + rotation vector** (an error-state filter on
SE(3) ≅ R³ × SO(3), the rotation kept as a reference ʷR̄_M and a small left perturbation θ):

    state  x = [ʷr_M, ʷṙ_M, θ, ʷω_M]  (12),   ʷR_M = exp(S(θ)) ʷR̄_M   (θ is folded into ʷR̄_M after every update)
    model  ṙ = v, v̇ = w_a,  θ̇ = ω (world-frame angular velocity), ω̇ = w_α
           w_a, w_α white, spectral densities q_linear [m²/s³], q_angular [rad²/s³] per axis
    meas.  z = [ʷr̂_M,k ; log(ʷR̂_M,k ʷR̄_Mᵀ)],  noise std sigma_position [m], sigma_rotation [rad] per axis

Output: ``TwistEstimate`` (ʷṙ_M, ʷω_M, their 6x6 covariance, converged). There is **no output until the
filter has converged**: at least ``min_updates`` updates, the velocity standard deviations below
``converged_linear_std`` / ``converged_angular_std`` (these two depend only on time), and the measurements
agreeing with the model: the running mean of the normalised innovation squared (NIS, 6 dof, expected value
6) over the last ``min_updates`` updates at most ``max_mean_nis`` -- while the GA is still converging onto
the marker its estimates jump by centimetres per frame and the filter must not publish a twist from them.
The filter **resets on loss of the target**: no valid estimate for longer than ``max_gap`` (sim time), or
``max_rejects`` consecutive measurements rejected by the innovation gate (χ², 6 dof; a GA jump to a wrong
pose). A reset starts again from the next valid estimate.

The published (and fed-forward) twist is only its **significant part** (``shrink_twist``): each part v (linear,
angular; 3 dof) scaled by max(0, 1 − k / vᵀ P_v⁻¹ v) (positive-part James-Stein shrinkage, k =
``twist_shrinkage`` = 3): a still target's noise (vᵀ P_v⁻¹ v ≈ χ²₃) is fed forward as (almost) nothing.

How the noise parameters were chosen (defaults of ``TargetMotionConfig``):
* sigma_position / sigma_rotation: the scatter of ʷT̂_M against the true marker pose on the benchmark's lockstep
  runs (``estimate_error`` in benchmarks/results/bench_feedforward.json, evaluation only: ≈ 1 mm along the optical
  axis, 0.2-0.4 mm across it, 1.5-4 mrad).
* q_linear, q_angular: by replaying this filter offline over the recorded estimates of ``hand/none`` runs
  (``bench_feedforward.py replay`` -> benchmarks/results/target_filter_replay.json): the smaller q, the less twist
  noise on a still target and the smaller the twist error on E3 (period 40 s); the velocity time constant
  (σ²/q)^(1/3) ≈ 1 s is still short against the targets the suite drives. The unit tests check tracking, noise
  and the shrinkage on synthetic data.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from vs_interfaces.params import from_spec, spec_config

from .params import SPECS

#: χ² quantile, 6 degrees of freedom, 99.9 %: the innovation gate.
CHI2_6_999 = 22.458


@dataclass(frozen=True)
@spec_config(SPECS)
class TargetMotionConfig:
    """Defaults and ranges of the ``from_spec()`` fields: the ``target_*`` parameters of ``params.SPECS``."""

    sigma_position: float = from_spec("target_sigma_position")  #: measurement noise std of ʷr̂_M [m]
    sigma_rotation: float = from_spec("target_sigma_rotation")  #: ... of the rotation vector per axis [rad]
    q_linear: float = from_spec("target_q_linear")  #: spectral density of the white linear accel. [m²/s³]
    q_angular: float = from_spec("target_q_angular")  #: ... of the white angular acceleration [rad²/s³]
    initial_linear_std: float = 0.5  #: prior std of ʷṙ_M at (re)start [m/s]
    initial_angular_std: float = 1.0  #: prior std of ʷω_M at (re)start [rad/s]
    max_gap: float = from_spec("target_max_gap")  #: no valid estimate for longer than this: target lost, reset [s]
    min_updates: int = from_spec("target_min_updates")  #: updates before any output
    #: output only once std(ʷṙ_M) per axis is below this [m/s]
    converged_linear_std: float = from_spec("target_converged_linear_std")
    converged_angular_std: float = from_spec("target_converged_angular_std")  #: ... and std(ʷω_M) [rad/s]
    #: shrinkage constant k of the output twist, per part: v · max(0, 1 − k / (vᵀ P_v⁻¹ v)) (0 = off)
    twist_shrinkage: float = from_spec("target_twist_shrinkage")
    gate: float = CHI2_6_999  #: Mahalanobis² above which a measurement is rejected (0 = no gate)
    max_rejects: int = 5  #: consecutive rejected measurements that reset the filter
    #: converged only while the running mean NIS is at most this (expected: 6)
    max_mean_nis: float = from_spec("target_max_mean_nis")

    def validate(self) -> TargetMotionConfig:
        # each from_spec() field's range: params.SPECS, checked on construction; these are the filter's own
        for name in ("initial_linear_std", "initial_angular_std"):
            v = float(getattr(self, name))
            if not (np.isfinite(v) and v > 0.0):
                raise ValueError(f"target motion {name} must be finite and > 0, got {v}")
        if not (np.isfinite(self.gate) and self.gate >= 0.0):
            raise ValueError(f"target motion gate must be finite and >= 0, got {self.gate}")
        if int(self.max_rejects) < 1:
            raise ValueError("target motion max_rejects must be >= 1")
        return self


@dataclass(frozen=True)
class TwistEstimate:
    """ʷφ̇_M at ``stamp_s``: linear velocity of Σ_M's origin and angular velocity, both in Σ_W."""

    stamp_s: float
    linear: np.ndarray  #: ʷṙ_M [m/s]: the significant part of the filter's velocity (``shrink_twist``)
    angular: np.ndarray  #: ʷω_M [rad/s]: ... of its angular velocity
    covariance: np.ndarray  #: 6x6 of the filter's [ʷṙ_M; ʷω_M]
    converged: bool  #: False: do not use (the fields hold the filter's current, unconverged values)
    #: the filter's [ʷṙ_M; ʷω_M] before the shrinkage
    raw: np.ndarray = field(default_factory=lambda: np.zeros(6))
    #: vᵀ P_v⁻¹ v of the linear and the angular part (χ², 3 dof each)
    significance: np.ndarray = field(default_factory=lambda: np.zeros(2))

    @property
    def twist(self) -> np.ndarray:
        return np.concatenate([self.linear, self.angular])


def shrink_twist(raw: np.ndarray, covariance: np.ndarray, k: float) -> tuple[np.ndarray, np.ndarray]:
    """The statistically significant part of a twist estimate: each part v (linear, angular; 3 dof) scaled by
    max(0, 1 − k / d²), d² = vᵀ P_v⁻¹ v its squared Mahalanobis norm under the filter's covariance P_v
    (positive-part James-Stein shrinkage towards zero). A still target's twist (d² ≈ χ²₃, mean ≤ 3) is fed
    forward as (almost) nothing; a clearly moving one (d² ≫ k) nearly in full. Returns (twist, [d²_lin, d²_ang])."""
    out = np.array(raw, dtype=float)
    d2 = np.zeros(2)
    for n, i in enumerate((slice(0, 3), slice(3, 6))):
        v = out[i]
        d2[n] = float(v @ np.linalg.solve(covariance[i, i], v))
        if k > 0.0:
            out[i] = v * max(0.0, 1.0 - k / d2[n]) if d2[n] > 0.0 else 0.0
    return out, d2


def world_marker(w_T_c: pin.SE3, c_T_m: pin.SE3) -> pin.SE3:
    """ʷT̂_M = ʷT_C(q) ᶜT̂_M."""
    return w_T_c * c_T_m


class TargetMotionFilter:
    """Constant-velocity Kalman filter of the marker's pose in Σ_W (see the module docstring)."""

    def __init__(self, config: TargetMotionConfig = TargetMotionConfig()):
        self.config = config.validate()
        self.resets = 0  #: resets since construction (loss of target, gate)
        self.rejected = 0  #: measurements rejected by the gate since construction
        self.reset()

    # --- state --------------------------------------------------------------------------------------
    def reset(self) -> None:
        self.x = np.zeros(12)  # [r, v, θ, ω]
        self.P = np.eye(12)
        self.R_ref = np.eye(3)
        self.t: float | None = None  # stamp of the state
        self.t_valid: float | None = None  # stamp of the last accepted measurement
        self.updates = 0
        self._rejects_in_row = 0
        self.mean_nis = float("inf")  # running mean of the NIS over the last min_updates updates

    @property
    def initialised(self) -> bool:
        return self.t is not None

    def _init(self, stamp_s: float, w_T_m: pin.SE3) -> None:
        c = self.config
        self.reset()
        self.x[0:3] = w_T_m.translation
        self.R_ref = np.array(w_T_m.rotation)
        self.P = np.diag(
            np.concatenate(
                [
                    np.full(3, c.sigma_position**2),
                    np.full(3, c.initial_linear_std**2),
                    np.full(3, c.sigma_rotation**2),
                    np.full(3, c.initial_angular_std**2),
                ]
            )
        )
        self.t = self.t_valid = float(stamp_s)
        self.updates = 1

    def _predict(self, stamp_s: float) -> None:
        dt = stamp_s - self.t
        if dt <= 0.0:
            return
        c = self.config
        F = np.eye(12)
        Q = np.zeros((12, 12))
        for base, q in ((0, c.q_linear), (6, c.q_angular)):
            i = np.arange(base, base + 3)
            F[i, i + 3] = dt
            Q[i, i] = q * dt**3 / 3.0  # white-acceleration (Wiener) process noise
            Q[i, i + 3] = Q[i + 3, i] = q * dt**2 / 2.0
            Q[i + 3, i + 3] = q * dt
        self.x = F @ self.x
        self.P = F @ self.P @ F.T + Q
        self.t = float(stamp_s)

    def _fold_rotation(self) -> None:
        """ʷR̄_M ← exp(S(θ)) ʷR̄_M, θ ← 0 (first order: the covariance of θ is kept)."""
        self.R_ref = pin.exp3(self.x[6:9]) @ self.R_ref
        self.x[6:9] = 0.0

    # --- the filter's inputs --------------------------------------------------------------------------
    def update(self, stamp_s: float, w_T_m: pin.SE3) -> bool:
        """A valid estimate ʷT̂_M at ``stamp_s`` [s]. Returns False when the gate rejected it."""
        c = self.config
        if self.t is None or self.t_valid is None or stamp_s - self.t_valid > c.max_gap or stamp_s < self.t:
            if self.t is not None:
                self.resets += 1
            self._init(stamp_s, w_T_m)
            return True
        self._predict(stamp_s)
        z = np.concatenate(
            [
                np.asarray(w_T_m.translation) - self.x[0:3],
                pin.log3(np.asarray(w_T_m.rotation) @ self.R_ref.T) - self.x[6:9],
            ]
        )  # innovation
        H = np.zeros((6, 12))
        H[0:3, 0:3] = np.eye(3)
        H[3:6, 6:9] = np.eye(3)
        Rm = np.diag(np.concatenate([np.full(3, c.sigma_position**2), np.full(3, c.sigma_rotation**2)]))
        S = H @ self.P @ H.T + Rm
        S_inv = np.linalg.inv(S)
        d2 = float(z @ S_inv @ z)
        if c.gate > 0.0 and d2 > c.gate:
            self.rejected += 1
            self._rejects_in_row += 1
            if self._rejects_in_row >= c.max_rejects:  # the filter, not the measurement, is wrong: restart
                self.resets += 1
                self._init(stamp_s, w_T_m)
            return False
        self._rejects_in_row = 0
        n = min(self.updates, self.config.min_updates)  # updates before this one (>= 1)
        self.mean_nis = d2 if not np.isfinite(self.mean_nis) else self.mean_nis + (d2 - self.mean_nis) / n
        K = self.P @ H.T @ S_inv
        self.x = self.x + K @ z
        I_KH = np.eye(12) - K @ H
        self.P = I_KH @ self.P @ I_KH.T + K @ Rm @ K.T  # Joseph form: stays symmetric positive definite
        self._fold_rotation()
        self.t_valid = float(stamp_s)
        self.updates += 1
        return True

    def miss(self, stamp_s: float) -> None:
        """No valid estimate at ``stamp_s``: predict only; reset when the target has been lost too long."""
        if self.t_valid is not None and stamp_s - self.t_valid > self.config.max_gap:
            self.resets += 1
            self.reset()

    # --- output -----------------------------------------------------------------------------------------
    def estimate(self) -> TwistEstimate | None:
        """The current ʷφ̇_M (``converged`` says whether to use it), or None before the first measurement."""
        if self.t is None:
            return None
        c = self.config
        idx = np.r_[3:6, 9:12]
        cov = self.P[np.ix_(idx, idx)].copy()
        std = np.sqrt(np.diag(cov))
        converged = bool(
            self.updates >= c.min_updates
            and np.all(std[:3] <= c.converged_linear_std)
            and np.all(std[3:] <= c.converged_angular_std)
            and self.mean_nis <= c.max_mean_nis
        )
        raw = np.concatenate([self.x[3:6], self.x[9:12]])
        twist, d2 = shrink_twist(raw, cov, c.twist_shrinkage)
        return TwistEstimate(self.t, twist[:3], twist[3:], cov, converged, raw=raw, significance=d2)

    def converged_twist(self) -> np.ndarray | None:
        """The significant [ʷṙ_M; ʷω_M] (after ``shrink_twist``) if converged, else None."""
        e = self.estimate()
        return e.twist if e is not None and e.converged else None

    def pose(self) -> pin.SE3 | None:
        """The filtered ʷT_M at the state's stamp."""
        if self.t is None:
            return None
        return pin.SE3(pin.exp3(self.x[6:9]) @ self.R_ref, self.x[0:3].copy())
