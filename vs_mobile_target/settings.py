"""``vs-mobile-target``'s settings from its parameter values: ``build(values) -> Settings`` (no rclpy).

The node's one conversion of its parameters, the same shape in every node package: ``params.SPECS`` (the
table) -> the resolved values (defaults filled in, each value checked, strictly: a bool or a numeric string is
not a number) -> the core's ``target.MobileTargetConfig`` (with its ``ProfileSpec``, gains and ``WorldConfig``;
their checks across parameters) and the node-level settings. Every refusal is a ``ValueError`` whose message
starts ``parameter <name>`` (``vs_interfaces.params.parameter_errors``); the node turns it into "refusing to
start", exit code 2, and ``vs-run`` runs the same ``build`` on a scenario's values before any process starts.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from vs_interfaces.params import parameter_errors, resolve, spec_kwargs

from .controller import TrackGains, TurnGains
from .params import SPECS
from .profiles import ProfileSpec
from .target import MobileTargetConfig
from .world import WorldConfig


@dataclass(frozen=True)
class Settings:
    config: MobileTargetConfig
    tf: bool  # publish /tf, /tf_static and the robot description


def node_defaults() -> dict[str, Any]:
    """The defaults the table leaves to the node (``None`` in ``SPECS``): none."""
    return {}


def build(values: Mapping[str, Any]) -> Settings:
    """The node's settings from its parameter values (missing ones take their defaults); ``ValueError``
    "parameter <name> ..." for a bad value or combination."""
    v = resolve(SPECS, values, strict=True)
    with parameter_errors():
        config = MobileTargetConfig(
            profile=ProfileSpec(turn_amplitude=math.radians(v["turn_amplitude_deg"]), **spec_kwargs(ProfileSpec, v)),
            turn_gains=TurnGains(**spec_kwargs(TurnGains, v)),
            track_gains=TrackGains(**spec_kwargs(TrackGains, v)),
            world=WorldConfig(**spec_kwargs(WorldConfig, v)),
            initial_yaw=math.radians(v["initial_yaw_deg"]),
            **spec_kwargs(MobileTargetConfig, v),
        ).validate()
    return Settings(config, v["tf"])
