"""``MobileTarget``: the two-wheeled robot that carries the marker, as a core that knows no topics
(no rclpy; MoveIt Servo's ``Servo`` is the model, ``node.py`` is the thin ``ServoNode``).

Hand it a sim time, it advances its own PyBullet world in fixed physics steps up to that time and hands
back a ``TargetState``: the true ʷT_R and ʷT_M (ground truth), the wheel odometry, the wheel joints, the
reference and a status with a message.

Time. Sim time is integer nanoseconds. The world steps at a whole number of Hz; step n is at
t(n) = round(n·10⁹/physics_rate) ns — vs_sim's own convention, so with the default 1200 Hz (vs_sim's default
rate) the robot's steps fall on exactly the same instants as vs_sim's, and a 30 fps frame time t_k is exactly
the robot's step 40k. ``advance_to(t)`` steps up to the last step n with t(n) <= t and reports that state
for the time t. The state reported for t is therefore a function of t alone — not of how the times before
it were spaced — and two runs given the same times give bit-identical states. A time earlier than the
previous one means a new run: the world is rebuilt from scratch (``reset``) and replays from t = 0, status
``RESET``.

Placement, Eq. (24). ʷT_R(0) = [R_z(θ0) | (x0, y0, 0)]; the paper prints x0 = −1938 mm, but the marker must be
in front of the camera, whose optical axis at ʷT_E0 (Eq. 15) points along +x_W: the default is x0 = +1.938 m,
which puts the marker (Eq. 20 and 25) 1.32 m ahead of Σ_E0 on its optical axis (ᴱ⁰T_M = [I | (0, 0, 1.32)]).
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from vs_interfaces.contract import R_T_M

from .controller import ControlStatus, TrackGains, TurnGains, WheelController
from .odometry import OdometryEstimate, WheelOdometry, planar_se3
from .params import DEFAULTS, from_spec, spec_config
from .profiles import ProfileSpec, Reference, reference
from .world import MobileWorld, WheelState, WorldConfig

NS_PER_S = 1_000_000_000


class TargetStatus(enum.IntEnum):
    HOLDING = 0  # standing still: profile ``still``, or waiting for the start delay
    MOVING = 1  # following the profile
    SATURATED = 2  # following the profile, wheel speeds limited by max_wheel_speed
    RESET = 3  # the clock went backwards: the world was rebuilt and replayed from t = 0

    @property
    def message(self) -> str:
        return _STATUS_MESSAGES[self]


_STATUS_MESSAGES = {
    TargetStatus.HOLDING: "holding the start pose",
    TargetStatus.MOVING: "following the motion profile",
    TargetStatus.SATURATED: "following the motion profile, wheel speeds saturated",
    TargetStatus.RESET: "clock jumped backwards: world reset and replayed from t = 0",
}


@dataclass(frozen=True)
@spec_config
class MobileTargetConfig:
    profile: ProfileSpec = field(default_factory=ProfileSpec)
    turn_gains: TurnGains = field(default_factory=TurnGains)
    track_gains: TrackGains = field(default_factory=TrackGains)
    world: WorldConfig = field(default_factory=WorldConfig)
    initial_x: float = from_spec()  # [m] Eq. (24), sign fixed (see module doc)
    initial_y: float = from_spec()  # [m]
    initial_yaw: float = math.radians(DEFAULTS["initial_yaw_deg"])  # [rad]
    physics_rate: float = from_spec()  # [Hz], a whole number (vs_sim's default rate: 40 steps per 30 fps frame)
    control_rate: float = from_spec()  # [Hz] the robot's controller; must divide physics_rate
    max_wheel_speed: float = from_spec()  # [m/s] rim speed limit of the controller
    max_wheel_accel: float = from_spec()  # [m/s²] rim acceleration limit of the controller (a ramp on the command)
    max_clock_jump: float = from_spec()  # [s] a time further ahead than this is refused, not stepped to

    def validate(self) -> MobileTargetConfig:
        self.profile.validate()
        self.turn_gains.validate()
        self.track_gains.validate()
        self.world.validate()
        # each from_spec() field's range: params.SPECS, checked on construction
        if not math.isfinite(self.initial_yaw):
            raise ValueError(f"initial_yaw must be finite, got {self.initial_yaw}")
        if not self.control_rate <= self.physics_rate:
            raise ValueError(f"control_rate {self.control_rate} Hz must be at most physics_rate {self.physics_rate} Hz")
        ratio = self.physics_rate / self.control_rate
        if abs(ratio - round(ratio)) > 1e-9 * ratio:
            raise ValueError(f"control_rate {self.control_rate} Hz must divide physics_rate {self.physics_rate} Hz")
        return self

    @property
    def rate(self) -> int:
        return int(self.physics_rate)

    def time_of(self, n: int) -> int:
        """t(n) = round(n·10⁹/rate) [ns] (round half up, as vs_sim)."""
        return (int(n) * NS_PER_S + self.rate // 2) // self.rate

    def step_at(self, t_ns: int) -> int:
        """The last step n with t(n) <= t_ns."""
        n = int(t_ns) * self.rate // NS_PER_S
        while self.time_of(n + 1) <= t_ns:
            n += 1
        while n > 0 and self.time_of(n) > t_ns:
            n -= 1
        return n

    @property
    def control_decimation(self) -> int:
        return int(round(self.physics_rate / self.control_rate))

    @property
    def w_T_r0(self) -> pin.SE3:
        """ʷT_R(0), Eq. (24) with the sign fix."""
        return planar_se3(self.initial_x, self.initial_y, self.initial_yaw)


@dataclass(frozen=True)
class TargetState:
    stamp_ns: int  # the time asked for (publish with exactly this stamp)
    world_ns: int  # the time of the world's last physics step (<= stamp_ns, within one step)
    w_T_r: pin.SE3  # ground truth ʷT_R
    w_T_m: pin.SE3  # ground truth ʷT_M = ʷT_R ᴿT_M, Eq. (25)
    odometry: OdometryEstimate  # wheel odometry in ``odom`` (= ʷT_R(0))
    reference: Reference  # what the controller was asked to follow at its last tick
    wheels: WheelState  # wheel joints (left, right)
    wheel_command: tuple[float, float]  # rim speeds (V_L, V_R) [m/s] of the last control tick
    steps: int  # physics steps taken by this call
    status: TargetStatus
    message: str

    @property
    def true_heading(self) -> float:
        """Yaw of ʷT_R [rad] in (−π, π]."""
        R = self.w_T_r.rotation
        return math.atan2(R[1, 0], R[0, 0])


class MobileTarget:
    """The robot: its world, odometry and controller, advanced by sim time."""

    def __init__(self, config: MobileTargetConfig):
        self.config = config.validate()
        world_cfg = WorldConfig(**{**config.world.__dict__, "time_step": 1.0 / config.rate})
        self.world = MobileWorld(world_cfg, config.w_T_r0)
        self.geometry = self.world.geometry
        self.odometry = WheelOdometry(self.geometry)
        self.controller = WheelController(
            config.profile.name,
            self.geometry,
            config.turn_gains,
            config.track_gains,
            config.max_wheel_speed,
            config.max_wheel_accel,
            1.0 / config.control_rate,
        )
        self.r_T_m = pin.SE3(R_T_M[:3, :3].copy(), R_T_M[:3, 3].copy())  # Eq. (20)
        self._last_stamp: int | None = None
        self.resets = 0
        self._start()

    # --- lifecycle ------------------------------------------------------------------------------------
    def _start(self) -> None:
        self._n = 0
        self.odometry.reset()
        self.controller.reset()
        w = self.world.wheel_state()
        self._odo = self.odometry.update(w.position, w.velocity)
        self._wheels = w
        self._ref = Reference()
        self._cmd = (0.0, 0.0)
        self._ctl_status = ControlStatus.OK

    def reset(self) -> None:
        """Rebuild the world from scratch and go back to t = 0 (bit-identical to a fresh start)."""
        self.world.reset()
        self._start()
        self._last_stamp = None
        self.resets += 1

    def close(self) -> None:
        self.world.close()

    @property
    def time_ns(self) -> int:
        return self.config.time_of(self._n)

    @property
    def last_stamp_ns(self) -> int | None:
        return self._last_stamp

    # --- the one call ---------------------------------------------------------------------------------
    def advance_to(self, t_ns: int) -> TargetState:
        """Step the world up to sim time ``t_ns`` and return the state for that time.

        Raises ``ValueError`` (and changes nothing) for a negative time or one more than ``max_clock_jump``
        ahead of the world. A time before the previous one resets the world first (status ``RESET``).
        """
        t_ns = int(t_ns)
        if t_ns < 0:
            raise ValueError(f"sim time must not be negative, got {t_ns} ns")
        previous = self._last_stamp
        backwards = previous is not None and t_ns < previous
        ahead = t_ns - (0 if backwards else self.time_ns)
        if ahead > self.config.max_clock_jump * NS_PER_S:
            raise ValueError(
                f"sim time {t_ns * 1e-9:.3f} s is {ahead * 1e-9:.1f} s ahead of the robot's world "
                f"(max_clock_jump = {self.config.max_clock_jump} s); not stepping"
            )
        if backwards:
            self.reset()
        decim = self.config.control_decimation
        target_n = self.config.step_at(t_ns)
        steps = 0
        while self._n < target_n:
            if self._n % decim == 0:
                self._control(self.config.time_of(self._n))
            self.world.step()
            self._n += 1
            steps += 1
            self._wheels = self.world.wheel_state()
            self._odo = self.odometry.update(self._wheels.position, self._wheels.velocity)
        self._last_stamp = t_ns
        if backwards:
            assert previous is not None  # backwards implies a previous stamp
            status = TargetStatus.RESET
            message = (
                f"{TargetStatus.RESET.message} (clock went from {previous * 1e-9:.6f} s back to {t_ns * 1e-9:.6f} s)"
            )
        else:
            status = self._steady_status()
            message = status.message
        return self._state(t_ns, steps, status, message)

    def state(self) -> TargetState:
        """The state at the last time advanced to (without stepping)."""
        t = self._last_stamp if self._last_stamp is not None else 0
        status = self._steady_status()
        return self._state(t, 0, status, status.message)

    # --- internals ------------------------------------------------------------------------------------
    def _control(self, t_ns: int) -> None:
        self._ref = reference(self.config.profile, t_ns / NS_PER_S)
        v_l, v_r, self._ctl_status = self.controller.wheel_speeds(self._ref, self._odo)
        self._cmd = (v_l, v_r)
        self.world.set_wheel_speeds(v_l, v_r)

    def _steady_status(self) -> TargetStatus:
        if not self._ref.active:
            return TargetStatus.HOLDING
        return TargetStatus.SATURATED if self._ctl_status == ControlStatus.SATURATED else TargetStatus.MOVING

    def _state(self, t_ns: int, steps: int, status: TargetStatus, message: str) -> TargetState:
        w_T_r = self.world.w_T_r()
        return TargetState(
            stamp_ns=t_ns,
            world_ns=self.time_ns,
            w_T_r=w_T_r,
            w_T_m=w_T_r * self.r_T_m,  # Eq. (25)
            odometry=self._odo,
            reference=self._ref,
            wheels=self._wheels,
            wheel_command=self._cmd,
            steps=steps,
            status=status,
            message=message,
        )


def heading_errors(theta_d: np.ndarray, theta: np.ndarray) -> dict[str, float]:
    """Max |θ_d − θ| and RMS (θ_d − θ) in degrees (for reports and benchmarks)."""
    e = np.degrees(np.asarray(theta_d, float) - np.asarray(theta, float))
    return {"max_deg": float(np.max(np.abs(e))), "rms_deg": float(np.sqrt(np.mean(e**2)))}
