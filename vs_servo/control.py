"""The position-based visual servo law of Song & Minami (Sec. 3, Eq. 4-12): the pure core (no rclpy).

MoveIt Servo style: ``ServoController`` knows no topics. Each control cycle hands it the measured ᶜT_M
(with its stamp), the goal sample ᶜᵈT_M(t), ᶜᵈṪ_M(t), the measured joint angles q with ʷR_C(q) and the
6x7 Jacobian ʷJ_C(q) of Σ_C (rows [linear; angular] in Σ_W, from the forward kinematics of the measured q,
not from ground truth), and it hands back a ``ServoResult``: q̇_d and a ``StatusCode`` with a message.

The law, one small function per equation:

* Eq. (6)   pose error ᶜT_{C,Cd} = ᶜT_M · ᶜᵈT_M⁻¹ (the desired camera frame seen from the camera).
* Eq. (7)   its rate ᶜṪ_{C,Cd} = ᶜṪ_M ᶜᵈT_M⁻¹ + ᶜT_M d(ᶜᵈT_M⁻¹)/dt, with ᶜṪ_M ≈ (ᶜT_M(t) − ᶜT_M(t−Δt))/Δt
  between consecutive estimates (Δt = stamp difference; no rate across a gap > ``rate_max_gap``), then an
  optional first-order low-pass (time constant ``rate_filter_tau``) on [ᶜṙ_{C,Cd}; ᶜω_{C,Cd}].
* Eq. (8-9) angular-velocity error S(ᶜω_{C,Cd}) = ᶜṘ_{C,Cd} ᶜR_{C,Cd}ᵀ (the skew-symmetric part is taken:
  a finite difference of rotation matrices is only skew to first order).
* Eq. (10)  ʷṙ_d = K_Pp ʷR_C ᶜr_{C,Cd} + K_Vp ʷR_C ᶜṙ_{C,Cd}.
* Eq. (11)  ʷω_d = K_Po ʷR_C ᶜΔε + K_Vo ʷR_C ᶜω_{C,Cd}, ᶜΔε = vector part of the quaternion of ᶜR_{C,Cd}
  (η ≥ 0), i.e. sin(θ/2)·axis: K_Po = 2 K_Pp makes the angle converge at the position's rate.
* Eq. (12)  q̇_d = J⁺ [ʷṙ_d; ʷω_d], J⁺ = Jᵀ(JJᵀ + λ²I)⁻¹ (λ = 0 away from singularities).

Beyond the paper, ``feedforward`` (default ``none``: the paper's controller, Eq. 10-11 as printed) adds the
desired hand twist, the time derivative of Eq. (4) ʷT_Cd(t) = ʷT_M(t) ᶜᵈT_M(t)⁻¹, to the PD twist before the
pseudo-inverse (so it passes the same speed limit and safety chain). With ᵐT_Cd = ᶜᵈT_M⁻¹, ʷR_M = ʷR_C ᶜR̂_M::

    ʷω_Cd = ʷω_M + ʷR_M ᵐω_Cd ,   ʷṙ_Cd = ʷṙ_M + ʷω_M × (ʷR_M ᵐr_Cd) + ʷR_M ᵐṙ_Cd

``goal``: only the goal's own (analytic, Eq. 19) rate ᵐṙ_Cd, ᵐω_Cd (the target is taken as still);
``goal_target``: plus the target's twist ʷφ̇_M = [ʷṙ_M; ʷω_M] estimated by the recogniser (PoseEstimate's
target_twist, never ground truth); while no converged estimate comes, only the goal term is used.

Then the safety layer (``safety``): hand speed limit, null-space joint-limit avoidance with the redundant
7th DoF, singularity slow-down/stop on the condition number, joint-position slow-down, joint-velocity
limits; every scale multiplies the whole vector (the direction is kept).

State machine of one cycle (non-latching: each cycle is judged on its own inputs):
STOPPED (a non-finite input or result; q̇_d = 0) > WAITING (no goal yet; with ``wait_for_valid``, no valid
estimate yet since the start) > HOLDING_LOST_TARGET (estimate
invalid or fitness below threshold -- only with ``on_invalid = "hold"``, the default -- or too old; q̇_d = 0)
> LIMIT (a safety scale < 1 is active) > TRACKING.
Losing the target, or stopping, forgets the previous estimate, so the first rate after a return is 0.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from enum import IntEnum

import numpy as np
import pinocchio as pin

from vs_interfaces import se3
from vs_interfaces.contract import N_JOINTS
from vs_interfaces.params import from_spec, spec_config, spec_kwargs

from . import safety
from .goals import GoalSample
from .params import FEEDFORWARD_MODES, ON_INVALID, SPECS  # noqa: F401 (the modes: re-exported)


class StatusCode(IntEnum):
    """Mirrors the constants of vs_interfaces/msg/ServoStatus.msg."""

    TRACKING = 0
    HOLDING_LOST_TARGET = 1
    LIMIT = 2
    STOPPED = 3
    WAITING = 4


STATUS_TEXT: dict[StatusCode, str] = {
    StatusCode.TRACKING: "tracking the goal",
    StatusCode.HOLDING_LOST_TARGET: "target lost: holding still (q_dot_d = 0)",
    StatusCode.LIMIT: "moving, slowed by the safety layer",
    StatusCode.STOPPED: "stopped: invalid input (q_dot_d = 0)",
    StatusCode.WAITING: "waiting for inputs (q_dot_d = 0)",
}


@dataclass(frozen=True)
@spec_config(SPECS)
class ServoParams:
    """The controller's parameters: defaults, ranges and meaning are those of ``params.SPECS`` (the single
    source; each ``from_spec()`` field is checked against its spec on construction).

    ``q_lower``/``q_upper``/``q_dot_max`` come from the URDF (``ArmKinematics``) unless overridden.
    """

    q_lower: np.ndarray
    q_upper: np.ndarray
    q_dot_max: np.ndarray
    k_pp: float = from_spec()
    k_vp: float = from_spec()
    k_po: float = from_spec()
    k_vo: float = from_spec()
    rate_filter_tau: float = from_spec()
    rate_max_gap: float = from_spec()
    fitness_threshold: float = from_spec()
    on_invalid: str = from_spec()  #: "hold" | "use": what an invalid / low-fitness estimate does
    wait_for_valid: bool = from_spec()  #: WAITING until the first valid estimate, then ``on_invalid``
    estimate_timeout: float = from_spec()
    singularity_slowdown: float = from_spec()
    singularity_stop: float = from_spec()
    damping: float = from_spec()
    damping_sigma: float = from_spec()
    joint_limit_margin: float = from_spec()
    null_space_gain: float = from_spec()
    null_space_activation: float = from_spec()
    max_linear_speed: float = from_spec()
    max_angular_speed: float = from_spec()
    feedforward: str = from_spec()

    @classmethod
    def from_values(cls, values: dict, q_lower, q_upper, q_dot_max) -> ServoParams:
        """From the node's parameter values (``params.SPECS`` names; others are ignored) and the URDF's
        limits; a non-empty ``joint_velocity_limits`` overrides ``q_dot_max``."""
        vmax = values.get("joint_velocity_limits")
        if vmax is not None and len(vmax) > 0:
            q_dot_max = vmax
        return cls(q_lower=q_lower, q_upper=q_upper, q_dot_max=q_dot_max, **spec_kwargs(cls, values))

    def __post_init__(self):
        for name in ("q_lower", "q_upper", "q_dot_max"):
            a = np.asarray(getattr(self, name), dtype=float).reshape(-1)
            if a.shape != (N_JOINTS,) or not np.all(np.isfinite(a)):
                raise ValueError(f"ServoParams.{name} must be {N_JOINTS} finite values, got {a.tolist()}")
            object.__setattr__(self, name, a)
        if np.any(self.q_upper <= self.q_lower):
            raise ValueError(f"joint limits must satisfy lower < upper: {self.q_lower} / {self.q_upper}")
        if np.any(self.q_dot_max <= 0):
            raise ValueError(f"joint velocity limits must be > 0, got {self.q_dot_max.tolist()}")
        if not self.singularity_slowdown < self.singularity_stop:  # safety.singularity_scale needs slowdown < stop
            raise ValueError(
                f"singularity_stop ({self.singularity_stop}) must be greater than "
                f"singularity_slowdown ({self.singularity_slowdown})"
            )


@dataclass(frozen=True)
class ServoResult:
    q_dot_d: np.ndarray  # (7,) rad/s, Eq. (12) after the safety layer
    status: StatusCode
    message: str
    position_error: np.ndarray = field(default_factory=lambda: np.full(3, np.nan))  # ᶜr_{C,Cd} [m]
    orientation_error: np.ndarray = field(default_factory=lambda: np.full(3, np.nan))  # ᶜΔε
    w_twist_d: np.ndarray = field(default_factory=lambda: np.zeros(6))  # [ʷṙ_d; ʷω_d] after the speed limit
    condition_number: float = float("nan")
    velocity_scale: float = 1.0  # product of every safety scale (1 = none; 0 = stopped by a limit)
    w_twist_ff: np.ndarray = field(default_factory=lambda: np.zeros(6))  # feed-forward [ʷṙ_Cd; ʷω_Cd] added
    target_twist_used: bool = False  # goal_target: the target's estimated twist was part of w_twist_ff

    def __iter__(self):  # ``q_dot_d, status = controller.step(...)``
        return iter((self.q_dot_d, self.status))


# --- the law, one function per equation --------------------------------------------------------------


def pose_error(c_T_m: pin.SE3, cd_T_m: pin.SE3) -> pin.SE3:
    """ᶜT_{C,Cd} = ᶜT_M · ᶜᵈT_M⁻¹: the desired camera frame Σ_Cd seen from the camera Σ_C."""
    return c_T_m * cd_T_m.inverse()  # Eq. (6)


def pose_error_rate(
    c_T_m: pin.SE3, c_T_m_prev: pin.SE3, dt: float, cd_T_m: pin.SE3, cd_T_m_dot: np.ndarray
) -> np.ndarray:
    """ᶜṪ_{C,Cd} (4x4) from a finite difference of the measured ᶜT_M and the goal's analytic rate."""
    c_T_m_dot = (c_T_m.homogeneous - c_T_m_prev.homogeneous) / dt  # ᶜṪ_M ≈ (ᶜT_M(t) − ᶜT_M(t−Δt)) / Δt
    m_T_cd = cd_T_m.inverse().homogeneous
    m_T_cd_dot = -m_T_cd @ cd_T_m_dot @ m_T_cd  # d(T⁻¹)/dt = −T⁻¹ Ṫ T⁻¹
    return c_T_m_dot @ m_T_cd + c_T_m.homogeneous @ m_T_cd_dot  # Eq. (7)


def angular_velocity_error(c_R_cd: np.ndarray, c_R_cd_dot: np.ndarray) -> np.ndarray:
    """ᶜω_{C,Cd} from S(ω) = Ṙ Rᵀ (skew-symmetric part)."""
    S = c_R_cd_dot @ c_R_cd.T  # Eq. (9)
    return pin.unSkew(0.5 * (S - S.T))


def quaternion_error(c_T_cd: pin.SE3) -> np.ndarray:
    """ᶜΔε: vector part of the unit quaternion (η ≥ 0) of ᶜR_{C,Cd} — sin(θ/2) times its axis."""
    return se3.se3_to_psi(c_T_cd)[3:]


def pd_twist(
    c_r_err: np.ndarray,
    c_r_err_dot: np.ndarray,
    c_eps_err: np.ndarray,
    c_omega_err: np.ndarray,
    w_R_c: np.ndarray,
    p: ServoParams,
) -> np.ndarray:
    """[ʷṙ_d; ʷω_d]: the PD laws in position and orientation, rotated from Σ_C into Σ_W with ʷR_C."""
    w_r_dot_d = p.k_pp * (w_R_c @ c_r_err) + p.k_vp * (w_R_c @ c_r_err_dot)  # Eq. (10)
    w_omega_d = p.k_po * (w_R_c @ c_eps_err) + p.k_vo * (w_R_c @ c_omega_err)  # Eq. (11)
    return np.concatenate([w_r_dot_d, w_omega_d])


def goal_feedforward(c_T_m: pin.SE3, goal: GoalSample, w_R_c: np.ndarray) -> np.ndarray:
    """[ʷR_M ᵐṙ_Cd; ʷR_M ᵐω_Cd]: the desired hand twist that the goal's own rate ᶜᵈṪ_M asks for (target
    still). d(ᵐT_Cd)/dt = −ᵐT_Cd ᶜᵈṪ_M ᵐT_Cd; ᵐω_Cd from S(ω) = Ṙ Rᵀ."""
    m_T_cd = goal.cd_T_m.inverse()
    H = m_T_cd.homogeneous
    H_dot = -H @ np.asarray(goal.cd_T_m_dot, float) @ H  # d(T⁻¹)/dt = −T⁻¹ Ṫ T⁻¹
    S = H_dot[:3, :3] @ H[:3, :3].T
    m_omega_cd = pin.unSkew(0.5 * (S - S.T))
    w_R_m = np.asarray(w_R_c, float) @ c_T_m.rotation
    return np.concatenate([w_R_m @ H_dot[:3, 3], w_R_m @ m_omega_cd])  # d/dt of Eq. (4), goal term


def target_feedforward(c_T_m: pin.SE3, goal: GoalSample, w_R_c: np.ndarray, w_twist_m: np.ndarray) -> np.ndarray:
    """[ʷṙ_M + ʷω_M × (ʷR_M ᵐr_Cd); ʷω_M]: the desired hand twist that the target's own twist asks for (the
    goal frame Σ_Cd rides rigidly on Σ_M)."""
    tw = np.asarray(w_twist_m, float)
    w_R_m = np.asarray(w_R_c, float) @ c_T_m.rotation
    w_r_m_cd = w_R_m @ goal.cd_T_m.inverse().translation  # ʷR_M ᵐr_Cd
    return np.concatenate([tw[:3] + np.cross(tw[3:], w_r_m_cd), tw[3:]])  # d/dt of Eq. (4), target term


def joint_velocity(w_J_c: np.ndarray, w_twist_d: np.ndarray, damping: float, damping_sigma: float):
    """q̇_d = J⁺ [ʷṙ_d; ʷω_d] with the damped pseudo-inverse; returns (q̇_d, J⁺, singular values)."""
    J_pinv, s = safety.damped_pinv(w_J_c, damping, damping_sigma)
    return J_pinv @ w_twist_d, J_pinv, s  # Eq. (12)


# --- the controller ----------------------------------------------------------------------------------


def _nonfinite(**arrays) -> str:
    for name, a in arrays.items():
        if a is None:
            continue
        if isinstance(a, pin.SE3):
            a = a.homogeneous
        if not np.all(np.isfinite(np.asarray(a, dtype=float))):
            return name
    return ""


class ServoController:
    """The visual servo law plus its safety layer, one ``step()`` per estimate.

    ``jacobian_fn(q) -> (6, 7)`` (optional, e.g. ``ArmKinematics().w_J_c``) lets the singularity rule tell
    motion towards a singularity from motion away from it; without it every motion near one is slowed.
    """

    def __init__(self, params: ServoParams, jacobian_fn: Callable[[np.ndarray], np.ndarray] | None = None):
        self.params = params
        self.jacobian_fn = jacobian_fn
        self.found = not params.wait_for_valid  #: a valid estimate has arrived (``wait_for_valid``)
        self.reset()

    def reset(self) -> None:
        """Forget the previous estimate and the filtered rate."""
        self._prev: tuple[pin.SE3, float] | None = None
        self._rate = np.zeros(6)  # filtered [ᶜṙ_{C,Cd}; ᶜω_{C,Cd}]

    def zero_result(self, status: StatusCode, detail: str, **kw) -> ServoResult:
        """q̇_d = 0 with ``status`` and its message (``detail`` appended)."""
        msg = STATUS_TEXT[status] + (f": {detail}" if detail else "")
        return ServoResult(np.zeros(N_JOINTS), status, msg, **kw)

    def invalid_reason(self, *, valid: bool, fitness: float | None) -> str:
        """Why the estimate is not a valid one (flagged invalid, or below ``fitness_threshold``); "" if it is."""
        if not valid:
            return "the estimate is flagged invalid"
        if fitness is not None and fitness < self.params.fitness_threshold:
            return f"fitness {fitness:.3f} < threshold {self.params.fitness_threshold:.3f}"
        return ""

    def lost_reason(self, stamp_s: float, *, valid: bool, fitness: float | None, now_s: float | None) -> str:
        p = self.params
        if p.on_invalid == "hold":  # "use": the paper's servo takes every estimate the GA gives
            invalid = self.invalid_reason(valid=valid, fitness=fitness)
            if invalid:
                return invalid
        if now_s is not None and now_s - stamp_s > p.estimate_timeout:
            return f"the estimate is {now_s - stamp_s:.3f} s old (> {p.estimate_timeout:g} s)"
        return ""

    def step(
        self,
        c_T_m: pin.SE3,
        stamp_s: float,
        goal: GoalSample | None,
        q: np.ndarray,
        w_R_c: np.ndarray,
        w_J_c: np.ndarray,
        *,
        valid: bool = True,
        fitness: float | None = None,
        now_s: float | None = None,
        target_twist: np.ndarray | None = None,
    ) -> ServoResult:
        """One control cycle for the estimate ᶜT_M stamped ``stamp_s`` (sim time [s]).

        ``valid``/``fitness`` come with the estimate; ``now_s`` (sim time) enables the age check;
        ``target_twist``: the recogniser's converged estimate of [ʷṙ_M; ʷω_M] (used by ``goal_target``).
        """
        p = self.params
        q = np.asarray(q, dtype=float).reshape(-1)
        w_R_c = np.asarray(w_R_c, dtype=float)
        w_J_c = np.asarray(w_J_c, dtype=float)
        if q.shape != (N_JOINTS,) or w_R_c.shape != (3, 3) or w_J_c.shape != (6, N_JOINTS):
            self.reset()
            return self.zero_result(
                StatusCode.STOPPED, f"bad shapes q {q.shape}, w_R_c {w_R_c.shape}, w_J_c {w_J_c.shape}"
            )
        bad = _nonfinite(
            c_T_m=c_T_m,
            stamp=stamp_s,
            q=q,
            w_R_c=w_R_c,
            w_J_c=w_J_c,
            cd_T_m=None if goal is None else goal.cd_T_m,
            cd_T_m_dot=None if goal is None else goal.cd_T_m_dot,
            fitness=fitness,
            now=now_s,
            target_twist=target_twist,
        )
        if bad:
            self.reset()
            return self.zero_result(StatusCode.STOPPED, f"{bad} is not finite")
        if goal is None:
            return self.zero_result(StatusCode.WAITING, "no servo goal yet")

        c_T_cd = pose_error(c_T_m, goal.cd_T_m)  # Eq. (6)
        c_r_err = c_T_cd.translation.copy()
        c_eps_err = quaternion_error(c_T_cd)
        errors = dict(position_error=c_r_err, orientation_error=c_eps_err)

        if not self.found:
            if self.invalid_reason(valid=valid, fitness=fitness):
                return self.zero_result(StatusCode.WAITING, "no valid estimate yet (wait_for_valid)", **errors)
            self.found = True
        reason = self.lost_reason(stamp_s, valid=valid, fitness=fitness, now_s=now_s)
        if reason:
            self.reset()
            return self.zero_result(StatusCode.HOLDING_LOST_TARGET, reason, **errors)

        # Eq. (7)-(9): the error rate, by finite difference between consecutive estimates.
        raw = None
        if self._prev is not None:
            c_T_m_prev, t_prev = self._prev
            dt = stamp_s - t_prev
            if 0.0 < dt <= p.rate_max_gap:
                c_T_cd_dot = pose_error_rate(c_T_m, c_T_m_prev, dt, goal.cd_T_m, goal.cd_T_m_dot)  # Eq. (7)
                raw = np.concatenate([c_T_cd_dot[:3, 3], angular_velocity_error(c_T_cd.rotation, c_T_cd_dot[:3, :3])])
        if raw is None:
            self._rate = np.zeros(6)
        elif p.rate_filter_tau > 0.0:
            alpha = dt / (p.rate_filter_tau + dt)  # first-order low-pass, time constant rate_filter_tau
            self._rate = self._rate + alpha * (raw - self._rate)
        else:
            self._rate = raw
        self._prev = (c_T_m, float(stamp_s))

        twist = pd_twist(c_r_err, self._rate[:3], c_eps_err, self._rate[3:], w_R_c, p)  # Eq. (10)-(11)
        ff = np.zeros(6)
        target_used = False
        if p.feedforward != "none":  # beyond the paper: d/dt of Eq. (4), before the pseudo-inverse
            ff = goal_feedforward(c_T_m, goal, w_R_c)
            if p.feedforward == "goal_target" and target_twist is not None:
                ff = ff + target_feedforward(c_T_m, goal, w_R_c, target_twist)
                target_used = True
            twist = twist + ff
        scales: list[tuple[float, str]] = [safety.twist_speed_scale(twist, p.max_linear_speed, p.max_angular_speed)]
        twist = twist * scales[0][0]

        q_dot, J_pinv, s = joint_velocity(w_J_c, twist, p.damping, p.damping_sigma)  # Eq. (12)
        kappa = safety.condition_number(s)
        if p.null_space_gain > 0.0:
            q_dot_0 = safety.joint_limit_avoidance(q, p.q_lower, p.q_upper, p.null_space_activation, p.null_space_gain)
            q_dot = q_dot + (np.eye(N_JOINTS) - J_pinv @ w_J_c) @ q_dot_0  # null space of J: 7th DoF

        n = float(np.max(np.abs(q_dot)))
        kappa_ahead = None
        if self.jacobian_fn is not None and kappa >= p.singularity_slowdown and n > 0.0:
            s_ahead = np.linalg.svd(self.jacobian_fn(q + q_dot * (1e-3 / n)), compute_uv=False)
            kappa_ahead = safety.condition_number(s_ahead)  # κ a 1 mrad step ahead: towards or away?
        scales.append(
            safety.singularity_scale(kappa, kappa_ahead, p.singularity_slowdown, p.singularity_stop)
            if n > 0.0
            else (1.0, "")
        )
        q_dot = q_dot * scales[-1][0]
        scales.append(safety.joint_position_scale(q, q_dot, p.q_lower, p.q_upper, p.joint_limit_margin))
        q_dot = q_dot * scales[-1][0]
        scales.append(safety.joint_velocity_scale(q_dot, p.q_dot_max))
        q_dot = q_dot * scales[-1][0]

        total = float(np.prod([sc for sc, _ in scales]))
        common = dict(
            errors,
            w_twist_d=twist,
            condition_number=kappa,
            velocity_scale=total,
            w_twist_ff=ff,
            target_twist_used=target_used,
        )
        if not np.all(np.isfinite(q_dot)):
            self.reset()
            return self.zero_result(StatusCode.STOPPED, "the command is not finite", **common)
        reasons = "; ".join(r for sc, r in scales if r and sc < 1.0)
        if reasons:
            return ServoResult(q_dot, StatusCode.LIMIT, f"{STATUS_TEXT[StatusCode.LIMIT]}: {reasons}", **common)
        return ServoResult(q_dot, StatusCode.TRACKING, STATUS_TEXT[StatusCode.TRACKING], **common)
