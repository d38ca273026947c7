"""Motion profiles of the mobile robot: the reference it follows with its own closed loop (no rclpy).

Every profile gives, at profile time τ = t − start_delay (the robot stands still while τ < 0, as in the
paper, where the hand converges first), a reference pose (x, y, θ) in the odometry frame ``odom`` (= Σ_R at
t = 0) and its body velocities (v, ω):

``still``   stays where it was placed.
``turn``    turns on the spot about z_R: θ_d = a·sin(2πτ/T) (Eq. 21; a = 8°, T = 40 s in the paper).
            (The printed Eq. 21 reads "a sin(2π/T) t"; the sine of 2πt/T is what the text and Fig. 13-14 mean.)
``line``    back and forth along x_R of the start pose over ``distance`` (negative = backwards first) at
            ``speed``, with a trapezoidal speed profile: each leg speeds up and slows down at ``accel``, so
            the reference never asks for more than the tyres can give (an instant reversal at 0.2 m/s left the
            robot 8 cm behind its reference). The direction of the line is the robot's heading at placement:
            a differential drive cannot move sideways.
``circle``  drives a circle of ``radius`` at ``speed``: the centre is ``radius`` to the left of the start pose
            (to the right for a negative radius); a negative speed drives it backwards.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .params import DEFAULTS, from_spec, spec_config


@dataclass(frozen=True)
class Reference:
    """Reference pose in ``odom`` and body velocities at one instant."""

    x: float = 0.0
    y: float = 0.0
    theta: float = 0.0
    v: float = 0.0
    omega: float = 0.0
    active: bool = False  # False while the robot waits for its start delay


@dataclass(frozen=True)
@spec_config
class ProfileSpec:
    """All profile parameters (only those of the chosen ``name`` matter); defaults and ranges from
    ``params.SPECS``."""

    name: str = from_spec("profile")
    start_delay: float = from_spec()  # [s] of sim time before the profile starts
    turn_amplitude: float = math.radians(DEFAULTS["turn_amplitude_deg"])  # a [rad], Eq. 21
    turn_period: float = from_spec()  # T [s], Eq. 21
    line_distance: float = from_spec()  # [m], signed
    line_speed: float = from_spec()  # [m/s] > 0
    line_accel: float = from_spec()  # [m/s²] > 0, speeding up / slowing down at each end of a leg
    circle_radius: float = from_spec()  # [m], signed
    circle_speed: float = from_spec()  # [m/s], signed

    def validate(self) -> ProfileSpec:
        # the name, and each from_spec() field's range: checked against params.SPECS on construction
        if not math.isfinite(self.turn_amplitude):
            raise ValueError(f"turn_amplitude must be finite, got {self.turn_amplitude}")
        if not 0.0 <= self.turn_amplitude <= math.pi:
            raise ValueError(f"turn_amplitude must be in [0, 180] degrees, got {math.degrees(self.turn_amplitude)}")
        return self


def reference(spec: ProfileSpec, t: float) -> Reference:
    """The reference at sim time ``t`` [s] (pure function of ``t``)."""
    tau = t - spec.start_delay
    if spec.name == "still" or tau < 0.0:
        return Reference()
    if spec.name == "turn":
        w = 2.0 * math.pi / spec.turn_period
        theta_d = spec.turn_amplitude * math.sin(w * tau)  # Eq. (21)
        return Reference(theta=theta_d, omega=spec.turn_amplitude * w * math.cos(w * tau), active=True)
    if spec.name == "line":
        d = abs(spec.line_distance)
        t_leg = leg_duration(d, spec.line_speed, spec.line_accel)
        u = math.fmod(tau, 2.0 * t_leg)  # time within one back-and-forth
        sign = math.copysign(1.0, spec.line_distance)
        if u <= t_leg:
            s, v = _leg(u, d, spec.line_speed, spec.line_accel)
        else:
            s, v = _leg(u - t_leg, d, spec.line_speed, spec.line_accel)
            s, v = d - s, -v
        return Reference(x=sign * s, v=sign * v, active=True)
    if spec.name == "circle":
        R, v = spec.circle_radius, spec.circle_speed
        phi = v * tau / R
        return Reference(x=R * math.sin(phi), y=R * (1.0 - math.cos(phi)), theta=phi, v=v, omega=v / R, active=True)
    raise ValueError(f"unknown profile {spec.name!r}")


def leg_duration(d: float, v: float, a: float) -> float:
    """Duration of one leg of length d with top speed v and acceleration a (trapezoid, or triangle if short)."""
    if d >= v * v / a:
        return d / v + v / a
    return 2.0 * math.sqrt(d / a)


def _leg(t: float, d: float, v: float, a: float) -> tuple[float, float]:
    """(distance, speed) at time t into a leg of length d: speed up at a, cruise at v, slow down at a."""
    t_a = v / a if d >= v * v / a else math.sqrt(d / a)
    v_top = a * t_a
    t_end = leg_duration(d, v, a)
    if t < t_a:
        return 0.5 * a * t * t, a * t
    if t <= t_end - t_a:
        return 0.5 * a * t_a * t_a + v_top * (t - t_a), v_top
    r = max(0.0, t_end - t)
    return d - 0.5 * a * r * r, a * r
