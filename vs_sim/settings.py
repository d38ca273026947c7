"""``vs-sim``'s settings from its parameter values: ``build(values) -> Settings`` (no rclpy).

The node's one conversion of its parameters, the same shape in every node package: ``params.SPECS`` (the
table) -> the resolved values (defaults filled in, each value checked) -> the cores' configurations
(``core.SimConfig`` with the renderer's ``ImageEffects`` and ``MotionBlur``; their checks across parameters)
and the node-level settings. Every refusal is a ``ValueError`` whose message starts ``parameter <name>``
(``vs_interfaces.params.parameter_errors``); the node turns it into "refusing to start", exit code 2, and
``vs-run`` runs the same ``build`` on a scenario's values before any process starts.
"""

from __future__ import annotations

from collections.abc import Collection, Mapping
from dataclasses import dataclass
from typing import Any

import pinocchio as pin

from vs_interfaces.kinematics import urdf_arm
from vs_interfaces.params import parameter_errors, resolve, spec_kwargs
from vs_interfaces.se3 import quat_xyzw_to_se3

from .core import SimConfig, marker_pose_from_start
from .effects import ImageEffects, MotionBlur
from .params import REALISTIC, RIG_PAPER, SPECS
from .rig import RigConfig


@dataclass(frozen=True)
class Settings:
    config: SimConfig
    lockstep_timeout: float
    lockstep_overlap: bool
    startup_republish_period: float
    startup_settle: float
    startup_wait_for_nodes: tuple[str, ...]
    startup_timeout: float
    lockstep_hold_for_nodes: tuple[str, ...]
    duration: float
    marker_source: str
    w_T_m: pin.SE3  # the still marker (marker_source:=param)
    marker_from: str  # which parameter placed it


def node_defaults() -> dict[str, Any]:
    """The defaults the table leaves to the node (``None`` in ``SPECS``), as the node declares them: the URDF's
    joint velocity limits."""
    return {"velocity_limits": urdf_arm().velocity_limits.tolist()}


def build(values: Mapping[str, Any], given: Collection[str] | None = None) -> Settings:
    """The node's settings from its parameter values (missing ones take their defaults); ``ValueError``
    "parameter <name> ..." for a bad value or combination. ``realistic`` and ``rig:=paper`` fill in each of
    their parameters that was not ``given`` (the names set at start; default: the keys of ``values``), so a value
    given explicitly wins even when it equals the default (``rig_mount_frequency:=0.0``: a rigid mount)."""
    v = resolve(SPECS, values)
    explicit = set(values) if given is None else set(given)
    for switched, preset in ((v["realistic"], REALISTIC), (v["rig"] == "paper", RIG_PAPER)):
        if not switched:
            continue
        for name, value in preset.items():
            if name not in explicit:
                v[name] = list(value) if isinstance(value, tuple) else value
    with parameter_errors():
        effects = ImageEffects(
            **spec_kwargs(ImageEffects, v), camera_gains=((1.0, 1.0, 1.0), tuple(v["right_camera_gain"]))
        )
        blur = MotionBlur(**spec_kwargs(MotionBlur, v))
        rig = RigConfig(**spec_kwargs(RigConfig, v))
        config = SimConfig(
            **spec_kwargs(SimConfig, v),
            robot_visual=v["render_robot"] and v["marker_source"] == "topic",
            effects=effects,
            blur=blur,
            rig=rig,
        ).validate()
        if v["w_T_m"]:
            w = v["w_T_m"]
            w_T_m = quat_xyzw_to_se3(w[:3], w[3:], name="w_T_m")
            marker_from = "w_T_m"
        else:
            w_T_m = marker_pose_from_start(v["c_psi_m_at_start"], config.q_start, urdf_arm())
            marker_from = "c_psi_m_at_start"
    return Settings(
        config,
        v["lockstep_timeout"],
        bool(v["lockstep_overlap"]),
        v["startup_republish_period"],
        v["startup_settle"],
        tuple(n for n in v["startup_wait_for_nodes"] if n),
        v["startup_timeout"],
        tuple(n for n in v["lockstep_hold_for_nodes"] if n),
        v["duration"],
        v["marker_source"],
        w_T_m,
        marker_from,
    )
