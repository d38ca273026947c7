"""Wheel odometry of the differential drive (no rclpy).

The robot knows only its wheel encoders (joint angles φ_L, φ_R) and tachometers (φ̇_L, φ̇_R). From them:

* heading θ = θ(0) + r/b · (Δφ_R − Δφ_L) — a closed form of the encoder counts, never wrapped, so the
  turn controller (Eq. 22-23) sees a continuous angle;
* position by integrating each encoder increment as an arc of constant curvature: the planar motion over
  one sample is the SE(3) exponential of the body twist [Δs, 0, 0, 0, 0, Δθ] (exact for an arc);
* body twist (v, ω) from the wheel rates.

Everything is in the odometry frame ``odom``, which coincides with Σ_R at the first sample (ʷT_R(0)).
Slip between wheel and floor is what makes odometry differ from ground truth.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from .drive import DriveGeometry


@dataclass(frozen=True)
class OdometryEstimate:
    x: float  # [m] in odom
    y: float
    theta: float  # [rad], unwrapped
    v: float  # [m/s] forward, in Σ_R
    omega: float  # [rad/s]

    def odom_T_r(self) -> pin.SE3:
        return planar_se3(self.x, self.y, self.theta)


def planar_se3(x: float, y: float, theta: float) -> pin.SE3:
    """Pose on the floor: translation (x, y, 0), rotation R_z(θ) (Eq. 24's form)."""
    return pin.SE3(pin.utils.rotate("z", float(theta)), np.array([float(x), float(y), 0.0]))


class WheelOdometry:
    """Integrates encoder samples (φ_L, φ_R, φ̇_L, φ̇_R) into an ``OdometryEstimate``."""

    def __init__(self, geometry: DriveGeometry):
        self.geometry = geometry
        self.reset()

    def reset(self) -> None:
        self._phi0: tuple[float, float] | None = None
        self._phi_prev = (0.0, 0.0)
        self._x = self._y = self._theta = 0.0
        self._rates = (0.0, 0.0)

    @property
    def started(self) -> bool:
        return self._phi0 is not None

    def update(self, phi_lr: Iterable[float], phi_dot_lr: Iterable[float]) -> OdometryEstimate:
        """Feed one encoder sample (left, right) [rad] and tachometer sample [rad/s]."""
        phi_l, phi_r = (float(v) for v in phi_lr)
        rate_l, rate_r = (float(v) for v in phi_dot_lr)
        if not all(math.isfinite(v) for v in (phi_l, phi_r, rate_l, rate_r)):
            raise ValueError(f"wheel encoder sample is not finite: {[phi_l, phi_r]}, {[rate_l, rate_r]}")
        r, b = self.geometry.wheel_radius, self.geometry.track
        self._rates = (rate_l, rate_r)
        if self._phi0 is None:  # first sample: this is where odom is
            self._phi0 = (phi_l, phi_r)
            self._phi_prev = (phi_l, phi_r)
            return self.estimate()
        d_left, d_right = r * (phi_l - self._phi_prev[0]), r * (phi_r - self._phi_prev[1])
        ds = 0.5 * (d_left + d_right)
        dtheta = (d_right - d_left) / b
        # arc of constant curvature over the sample: the exponential of the body twist, in Σ_R(k-1)
        arc = pin.exp6(pin.Motion(np.array([ds, 0.0, 0.0, 0.0, 0.0, dtheta]))).translation
        ax, ay = float(arc[0]), float(arc[1])
        c, s = math.cos(self._theta), math.sin(self._theta)
        self._x += c * ax - s * ay
        self._y += s * ax + c * ay
        # heading: closed form of the encoder counts (no accumulated rounding, never wrapped)
        self._theta = r / b * ((phi_r - self._phi0[1]) - (phi_l - self._phi0[0]))
        self._phi_prev = (phi_l, phi_r)
        return self.estimate()

    def estimate(self) -> OdometryEstimate:
        r = self.geometry.wheel_radius
        v, omega = self.geometry.wheels_to_body(r * self._rates[0], r * self._rates[1])
        return OdometryEstimate(self._x, self._y, self._theta, v, omega)
