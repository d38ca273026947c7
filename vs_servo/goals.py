"""Servo goals ᶜᵈT_M(t): where the marker should be seen from the desired camera frame Σ_Cd (no rclpy).

A goal gives, at sim time t [s], a ``GoalSample``: the pose ᶜᵈT_M(t) and its time derivative ᶜᵈṪ_M(t)
(4x4, the derivative of the homogeneous matrix), both needed by Eq. (7).

* ``ConstantGoal``: a fixed ᶜᵈψ_M (E1 and E3: [0, 10, 900 mm, 0, 0, 0]); zero rate.
* ``SinusoidGoal``: Eq. (19), ᶜᵈx_M(τ) = A sin(2πτ/T), ᶜᵈy_M, ᶜᵈz_M constant, ᶜᵈε = 0; analytic rate.
  Goal time τ = t − start_time; before τ = 0 it holds the τ = 0 pose (x = 0) with zero rate.
* ``TopicGoal``: the latest pose received (e.g. from ``/servo/goal``), with the rate estimated by a finite
  difference of the last two messages while they are recent; ``None`` until the first one arrives.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike

from vs_interfaces import se3


@dataclass(frozen=True)
class GoalSample:
    cd_T_m: pin.SE3
    cd_T_m_dot: np.ndarray = field(default_factory=lambda: np.zeros((4, 4)))


class ConstantGoal:
    def __init__(self, cd_psi_m: ArrayLike) -> None:
        self.cd_T_m = se3.psi_to_se3(cd_psi_m, name="goal_c_psi_m")
        self._sample = GoalSample(self.cd_T_m)

    def sample(self, t: float) -> GoalSample:
        return self._sample


class SinusoidGoal:
    """Eq. (19): ᶜᵈx_M(τ) = A sin(2π τ / T), ᶜᵈy_M = y, ᶜᵈz_M = z, ᶜᵈε_M = 0, with τ = t − start_time."""

    def __init__(
        self, amplitude: float = 0.1, period: float = 40.0, y: float = 0.070, z: float = 1.300, start_time: float = 0.0
    ):
        if not (np.isfinite(amplitude) and np.isfinite(period) and period > 0):
            raise ValueError(
                f"sinusoid goal needs a finite amplitude and a positive period, got A={amplitude}, T={period}"
            )
        self.amplitude, self.period, self.y, self.z = float(amplitude), float(period), float(y), float(z)
        self.start_time = float(start_time)

    def sample(self, t: float) -> GoalSample:
        t = t - self.start_time
        if t <= 0.0:
            return GoalSample(pin.SE3(np.eye(3), np.array([0.0, self.y, self.z])))
        w = 2.0 * np.pi / self.period
        x = self.amplitude * np.sin(w * t)  # Eq. (19)
        x_dot = self.amplitude * w * np.cos(w * t)
        T_dot = np.zeros((4, 4))
        T_dot[0, 3] = x_dot
        return GoalSample(pin.SE3(np.eye(3), np.array([x, self.y, self.z])), T_dot)


class TopicGoal:
    """The latest goal pose received, with a finite-difference rate while consecutive goals are recent."""

    def __init__(self, max_gap: float = 0.2):
        self.max_gap = float(max_gap)
        self._last: tuple[pin.SE3, float] | None = None
        self._rate = np.zeros((4, 4))

    def update(self, cd_T_m: pin.SE3, stamp_s: float) -> None:
        if self._last is not None:
            prev, t_prev = self._last
            dt = stamp_s - t_prev
            if 0.0 < dt <= self.max_gap:
                self._rate = (cd_T_m.homogeneous - prev.homogeneous) / dt
            else:
                self._rate = np.zeros((4, 4))
        self._last = (cd_T_m, float(stamp_s))

    def sample(self, t: float) -> GoalSample | None:
        if self._last is None:
            return None
        T, stamp = self._last
        rate = self._rate if 0.0 <= t - stamp <= self.max_gap else np.zeros((4, 4))
        return GoalSample(T, rate.copy())


def make_goal(
    mode: str,
    *,
    c_psi_m: ArrayLike | None = None,
    amplitude: float = 0.1,
    period: float = 40.0,
    y: float = 0.070,
    z: float = 1.300,
    start_time: float = 0.0,
    max_gap: float = 0.2,
) -> ConstantGoal | SinusoidGoal | TopicGoal:
    """Goal from the node's parameters (``goal_mode`` = constant | sinusoid | topic)."""
    if mode == "constant":
        if c_psi_m is None:
            raise ValueError("goal_mode constant needs c_psi_m")
        return ConstantGoal(c_psi_m)
    if mode == "sinusoid":
        return SinusoidGoal(amplitude, period, y, z, start_time)
    if mode == "topic":
        return TopicGoal(max_gap)
    raise ValueError(f"goal_mode {mode!r} must be one of constant, sinusoid, topic")
