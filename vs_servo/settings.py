"""``vs-servo``'s settings from its parameter values: ``build(values) -> Settings`` (no rclpy).

The node's one conversion of its parameters, the same shape in every node package: ``params.SPECS`` (the
table) -> the resolved values (defaults filled in, each value checked) -> the core's ``control.ServoParams``
(with the URDF's joint limits; its checks across parameters) and the goal (``goals.make_goal``). Every refusal
is a ``ValueError`` whose message starts ``parameter <name>`` (``vs_interfaces.params.parameter_errors``); the
node turns it into "refusing to start", exit code 2, and ``vs-run`` runs the same ``build`` on a scenario's
values before any process starts.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from vs_interfaces.kinematics import urdf_arm
from vs_interfaces.params import parameter_errors, resolve

from .control import ServoParams
from .goals import ConstantGoal, SinusoidGoal, TopicGoal, make_goal
from .params import SPECS


@dataclass(frozen=True)
class Settings:
    params: ServoParams  # the controller's
    goal: ConstantGoal | SinusoidGoal | TopicGoal
    values: dict[str, Any]  # every parameter's resolved value (what the node reads beside the controller's)


def node_defaults() -> dict[str, Any]:
    """The defaults the table leaves to the node (``None`` in ``SPECS``), as the node declares them: the URDF's
    joint velocity limits."""
    return {"joint_velocity_limits": urdf_arm().velocity_limits.tolist()}


def build(values: Mapping[str, Any]) -> Settings:
    """The node's settings from its parameter values (missing ones take their defaults); ``ValueError``
    "parameter <name> ..." for a bad value or combination."""
    v = resolve(SPECS, values)
    arm = urdf_arm()
    with parameter_errors():
        params = ServoParams.from_values(v, arm.lower, arm.upper, arm.velocity_limits)
        goal = make_goal(
            v["goal_mode"],
            c_psi_m=v["goal_c_psi_m"],
            amplitude=v["sinusoid_amplitude"],
            period=v["sinusoid_period"],
            y=v["sinusoid_y"],
            z=v["sinusoid_z"],
            start_time=v["goal_start_time"],
            max_gap=v["rate_max_gap"],
        )
    return Settings(params, goal, v)
