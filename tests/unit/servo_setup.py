"""Controller set-ups shared by the vs_servo unit tests (imported by name: pytest puts tests/unit on sys.path)."""

from __future__ import annotations

from typing import Any

import numpy as np

from vs_interfaces.kinematics import ArmKinematics
from vs_interfaces.params import resolve
from vs_servo import params as P
from vs_servo.control import ServoController, ServoParams


def params(**kw: Any) -> ServoParams:
    """Generous limits (joints ±3 rad, 10 rad/s, 5 m/s, 10 rad/s) and no null-space motion; ``kw`` overrides."""
    base: dict[str, Any] = dict(
        q_lower=-np.full(7, 3.0),
        q_upper=np.full(7, 3.0),
        q_dot_max=np.full(7, 10.0),
        max_linear_speed=5.0,
        max_angular_speed=10.0,
        null_space_gain=0.0,
    )
    base.update(kw)
    return ServoParams(**base)


def controller(kin: ArmKinematics, **kw: Any) -> ServoController:
    """The controller of vs-servo's default parameters (``kw``: parameter overrides) on the PA-10."""
    values = resolve(P.SPECS, kw)
    return ServoController(
        ServoParams.from_values(values, kin.lower, kin.upper, kin.velocity_limits), jacobian_fn=kin.w_J_c
    )
