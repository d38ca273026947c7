"""The robot's own closed loop: reference + odometry -> wheel rim speeds (no rclpy).

* ``turn``: the paper's PD law on the heading, Eq. (22)-(23): V_R = kp(θ_d − θ) + kv(θ̇_d − θ̇), V_L = −V_R,
  with θ, θ̇ from wheel odometry. The paper gives no gains; see ``TurnGains``.
* ``line``, ``circle``: a unicycle trajectory tracker of Kanayama's form on the odometry pose (errors e_x,
  e_y, e_θ in Σ_R): v = v_r cos e_θ + k_x e_x,  ω = ω_r + k_y v_r e_y + k_θ sin e_θ. Linearised about the
  reference the cross-track error obeys s² + k_θ s + k_y v_r² = 0 for either sign of v_r, so the gains are
  scheduled on v_r for a speed-independent, critically damped response at ``omega`` [rad/s]:
  k_θ = 2·omega, k_y = omega²/v_r² (faded out below ``v_min``, where sideways errors cannot be removed).
  The heading term does not vanish at a reversal (v_r = 0), and the law is stable driving backwards.
* ``still``: the same tracker with the start pose as reference, so the robot holds where it was placed
  (zero speed commands alone let PyBullet's velocity motors creep by ~1e-5 m/s). Standing still it corrects
  along-track and heading errors; a sideways offset needs motion to remove (the robot is nonholonomic).

Rim speeds are saturated to ``max_wheel_speed`` and their change per control tick to ``max_wheel_accel``
(both wheels scaled alike, keeping the curvature): without the ramp a reversal of the ``line`` profile at
0.2 m/s asks the 5 N·m motors for more than the tyres' friction, and the wheels slip (odometry drifted
67 mm in 30 s).
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass

from .drive import DriveGeometry, saturate_wheels
from .odometry import OdometryEstimate
from .params import from_spec, spec_config
from .profiles import Reference


class ControlStatus(enum.IntEnum):
    OK = 0
    SATURATED = 1  # speed or acceleration limit active

    @property
    def message(self) -> str:
        return {
            ControlStatus.OK: "wheel speeds within limits",
            ControlStatus.SATURATED: "wheel speeds limited by max_wheel_speed or max_wheel_accel",
        }[self]


@dataclass(frozen=True)
@spec_config
class TurnGains:
    """Gains of Eq. (22). Not in the paper; chosen for the simulated robot (track b = 0.34 m):

    The heading loop is θ̇ = (2/b)·V_R. With these gains the closed loop follows a slow sinusoid with a lag of
    about θ̇_d·b/(2·kp) (0.095° at the paper's peak rate a·2π/T = 1.26°/s), and the velocity term kv acts as a
    feed-forward of θ̇_d. kv is limited by the sampled loop: (2/b)·kv must stay well below 1 at 100 Hz.
    """

    kp: float = from_spec("turn_kp")  # [m/s per rad]
    kv: float = from_spec("turn_kv")  # [m/s per rad/s]

    def validate(self) -> TurnGains:
        return self  # each field's range: params.SPECS, checked on construction


@dataclass(frozen=True)
@spec_config
class TrackGains:
    """Gains of the trajectory tracker for ``still``, ``line`` and ``circle`` (chosen, see the README)."""

    kx: float = from_spec("track_kx")  # [1/s] along-track
    omega: float = from_spec("track_omega")  # [rad/s] cross-track and heading natural frequency (critically damped)
    v_min: float = 0.02  # [m/s] below this reference speed the cross-track gain fades out

    def validate(self) -> TrackGains:
        # kx, omega: params.SPECS, checked on construction
        if not (math.isfinite(self.v_min) and self.v_min > 0.0):
            raise ValueError(f"track v_min must be > 0, got {self.v_min}")
        return self


def turn_wheel_speeds(ref: Reference, odo: OdometryEstimate, gains: TurnGains) -> tuple[float, float]:
    """Eq. (22)-(23): (V_L, V_R) for turning on the spot."""
    v_right = gains.kp * (ref.theta - odo.theta) + gains.kv * (ref.omega - odo.omega)  # Eq. (22)
    return -v_right, v_right  # Eq. (23)


def track_twist(ref: Reference, odo: OdometryEstimate, gains: TrackGains) -> tuple[float, float]:
    """Unicycle tracker: (v, ω) that drive the odometry pose onto the reference pose."""
    dx, dy = ref.x - odo.x, ref.y - odo.y
    c, s = math.cos(odo.theta), math.sin(odo.theta)
    e_x, e_y = c * dx + s * dy, -s * dx + c * dy  # position error in Σ_R
    e_th = math.atan2(math.sin(ref.theta - odo.theta), math.cos(ref.theta - odo.theta))
    k_y_v = gains.omega**2 * ref.v / max(ref.v * ref.v, gains.v_min**2)  # k_y·v_r with k_y = ω²/v_r²
    v = ref.v * math.cos(e_th) + gains.kx * e_x
    omega = ref.omega + k_y_v * e_y + 2.0 * gains.omega * math.sin(e_th)
    return v, omega


class WheelController:
    """Chooses the law for the profile and returns saturated rim speeds (V_L, V_R) with a status."""

    def __init__(
        self,
        profile: str,
        geometry: DriveGeometry,
        turn: TurnGains,
        track: TrackGains,
        max_wheel_speed: float,
        max_wheel_accel: float,
        period: float,
    ):
        for name, v in (
            ("max_wheel_speed", max_wheel_speed),
            ("max_wheel_accel", max_wheel_accel),
            ("control period", period),
        ):
            if not (math.isfinite(v) and v > 0.0):
                raise ValueError(f"{name} must be > 0, got {v}")
        self.profile = profile
        self.geometry = geometry
        self.turn = turn.validate()
        self.track = track.validate()
        self.max_wheel_speed = max_wheel_speed
        self.max_step = max_wheel_accel * period  # [m/s] per tick
        self.reset()

    def reset(self) -> None:
        self._last = (0.0, 0.0)

    def wheel_speeds(self, ref: Reference, odo: OdometryEstimate) -> tuple[float, float, ControlStatus]:
        """One control tick: (V_L, V_R) [m/s] and whether a limit was active."""
        if self.profile == "turn":
            v_l, v_r = turn_wheel_speeds(ref, odo, self.turn)
        else:
            v_l, v_r = self.geometry.body_to_wheels(*track_twist(ref, odo, self.track))
        v_l, v_r, sat = saturate_wheels(v_l, v_r, self.max_wheel_speed)
        d_l, d_r = v_l - self._last[0], v_r - self._last[1]
        peak = max(abs(d_l), abs(d_r))
        ramp = peak > self.max_step
        if ramp:
            s = self.max_step / peak
            v_l, v_r = self._last[0] + s * d_l, self._last[1] + s * d_r
        self._last = (v_l, v_r)
        return v_l, v_r, ControlStatus.SATURATED if (sat or ramp) else ControlStatus.OK
