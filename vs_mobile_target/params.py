"""Every parameter of ``vs-mobile-target`` in one table: name, default, range, description (no rclpy, no core).

The single source of every parameter (see ``vs_interfaces.params``): the cores' configs (``ProfileSpec``,
``TurnGains``, ``TrackGains``, ``WorldConfig``, ``MobileTargetConfig``) take their defaults and ranges from
here; the node declares exactly these and builds its settings with ``settings.build``, which checks everything
(this table's ranges, then the cores' checks across parameters) and raises ``ValueError`` naming the parameter;
``ros_main.run`` turns that into one clear log line and exit code 2. The README's table is generated from
``SPECS``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, TypeVar

from vs_interfaces import paper
from vs_interfaces import params as shared

INF = math.inf
PROFILES = ("still", "turn", "line", "circle")


@dataclass(frozen=True)
class ParamSpec(shared.ParamSpec):
    """The shared spec with this node's unbounded defaults and its wording of the constraints."""

    min: shared.Bound = -INF
    max: shared.Bound = INF

    @property
    def constraints(self) -> str:
        if self.choices:
            return "one of: " + ", ".join(self.choices)
        return "; ".join([f"range {self.interval()}"] + self.rules_text())


SPECS: tuple[ParamSpec, ...] = (
    # --- the motion -------------------------------------------------------------------------------------
    ParamSpec("profile", "still", "motion profile: still | turn (Eq. 21-23) | line | circle", choices=PROFILES),
    ParamSpec(
        "start_delay",
        20.0,
        "sim time the robot stands still before the profile starts (the hand converges first, as in the paper) [s]",
        0.0,
        1e6,
    ),
    ParamSpec(
        "turn_amplitude_deg",
        paper.E3_TURN_AMPLITUDE_DEG,
        "Eq. (21): amplitude a of theta_d = a sin(2 pi t / T) [deg]",
        0.0,
        180.0,
    ),
    ParamSpec("turn_period", paper.E3_TURN_PERIOD_S, "Eq. (21): period T [s]", 0.0, 1e6, exclusive_min=True),
    ParamSpec("turn_kp", 2.0, "Eq. (22): kp, heading error -> rim speed [m/s per rad]", 0.0, 100.0, exclusive_min=True),
    ParamSpec(
        "turn_kv",
        0.05,
        "Eq. (22): kv, heading-rate error -> rim speed [m/s per rad/s]; "
        "keep (2/track)*kv well below 1 for the 100 Hz loop",
        0.0,
        10.0,
    ),
    ParamSpec(
        "line_distance",
        0.3,
        "line profile: distance of the back-and-forth run along x_R of the start pose [m]; negative = backwards first",
        -100.0,
        100.0,
        nonzero=True,
    ),
    ParamSpec("line_speed", 0.05, "line profile: cruising speed [m/s]", 0.0, 5.0, exclusive_min=True),
    ParamSpec(
        "line_accel",
        0.5,
        "line profile: acceleration at both ends of each leg [m/s^2]",
        0.0,
        100.0,
        exclusive_min=True,
    ),
    ParamSpec(
        "circle_radius",
        0.5,
        "circle profile: radius [m]; centre to the left of the start pose, negative = to the right",
        -100.0,
        100.0,
        nonzero=True,
    ),
    ParamSpec(
        "circle_speed",
        0.05,
        "circle profile: speed along the circle [m/s]; negative = backwards",
        -5.0,
        5.0,
        nonzero=True,
    ),
    ParamSpec("track_kx", 2.0, "still/line/circle tracker: along-track gain [1/s]", 0.0, 100.0),
    ParamSpec(
        "track_omega",
        1.0,
        "still/line/circle tracker: natural frequency of the "
        "(critically damped) cross-track and heading response [rad/s]",
        0.0,
        50.0,
    ),
    # --- the placement, Eq. (24) ------------------------------------------------------------------------
    ParamSpec(
        "initial_x",
        paper.E3_INITIAL_X,
        "w_T_r(0): x on the floor [m]; the paper prints -1938 mm, but the marker "
        "must be in front of the camera (+x_W): +1.938 m reproduces E3",
        -1e3,
        1e3,
    ),
    ParamSpec("initial_y", 0.0, "w_T_r(0): y on the floor [m]", -1e3, 1e3),
    ParamSpec("initial_yaw_deg", 0.0, "w_T_r(0): heading about z_W [deg]", -360.0, 360.0),
    # --- the robot's hardware and world -----------------------------------------------------------------
    ParamSpec(
        "physics_rate",
        1200.0,
        "fixed physics step rate of the robot's own PyBullet world, a whole "
        "number of Hz; step n is at round(n 1e9 / rate) ns like vs_sim's (default 1200 Hz = vs_sim's, "
        "40 steps per 30 fps frame)",
        1.0,
        1e5,
        whole=True,
    ),
    ParamSpec(
        "control_rate",
        100.0,
        "rate of the robot's controller (must divide physics_rate) [Hz]",
        0.0,
        1e5,
        exclusive_min=True,
    ),
    ParamSpec("max_wheel_speed", 0.5, "rim speed limit of the controller [m/s]", 0.0, 10.0, exclusive_min=True),
    ParamSpec(
        "max_wheel_accel",
        1.0,
        "rim acceleration limit of the controller (a ramp on the command) [m/s^2]",
        0.0,
        100.0,
        exclusive_min=True,
    ),
    ParamSpec(
        "wheel_max_torque", 5.0, "torque limit of each wheel's velocity motor [N m]", 0.0, 1e3, exclusive_min=True
    ),
    ParamSpec(
        "floor_friction",
        0.8,
        "Coulomb friction coefficient of the floor (tyres 1.0, caster 0.0; Bullet multiplies the two)",
        0.0,
        10.0,
        exclusive_min=True,
    ),
    # --- input safety -----------------------------------------------------------------------------------
    ParamSpec(
        "max_clock_jump",
        300.0,
        "a /clock more than this ahead of the robot's world is refused "
        "(logged, dropped) instead of being stepped to [s]",
        0.0,
        1e6,
        exclusive_min=True,
    ),
    # --- visualisation ---------------------------------------------------------------------------------
    ParamSpec(
        "tf",
        True,
        "publish /tf (odom -> mobile_base from the wheel odometry, the wheels), /tf_static "
        "(world -> odom = w_T_R(0), fixed links) and /mobile_target/robot_description (the URDF)",
    ),
)

SPEC_BY_NAME = {s.name: s for s in SPECS}
DEFAULTS = {s.name: s.default for s in SPECS}


def check_value(spec: ParamSpec, value: Any) -> Any:
    """One value against its spec: a string among the choices, or a finite number within the bounds
    (an integer is accepted for a float parameter; a bool or a numeric string is not)."""
    return shared.check_value(spec, value, strict=True)


from_spec = shared.from_spec
_C = TypeVar("_C")


def spec_config(cls: type[_C]) -> type[_C]:
    """``vs_interfaces.params.spec_config`` with this table (strict checks)."""
    return shared.spec_config(SPECS, strict=True)(cls)
