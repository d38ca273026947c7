"""``vs-recognition``'s settings from its parameter values: ``build(values) -> Settings`` (no rclpy).

The node's one conversion of its parameters, the same shape in every node package: ``params.SPECS`` (the
table) -> the resolved values (``mff``'s aliases resolved, defaults filled in, each value checked) -> the cores'
configurations (``GAConfig``, ``FitnessConfig`` with the GA preset applied, ``BaselineConfig``,
``TargetMotionConfig``; their checks across parameters) and the node-level settings. Every refusal is a
``ValueError`` whose message starts ``parameter <name>`` (``vs_interfaces.params.parameter_errors``); the node
turns it into "refusing to start", exit code 2, and ``vs-run`` runs the same ``build`` on a scenario's values
before any process starts.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, fields
from typing import Any

from vs_interfaces.params import parameter_errors, resolve, spec_kwargs

from .baseline import BaselineConfig
from .fitness import FitnessConfig
from .ga import GAConfig
from .params import SPECS, mff_mode
from .presets import apply as apply_preset
from .target_motion import TargetMotionConfig


@dataclass(frozen=True)
class Settings:
    estimator: str
    ga_preset: str
    mff: str
    mff_velocity: str
    mff_max_dt: float
    joint_state_wait: float
    valid_threshold: float
    ga: GAConfig
    fitness: FitnessConfig
    baseline: BaselineConfig
    target: TargetMotionConfig
    debug_image: bool
    opencv_threads: int
    publish_match_timeout: float
    publish_match_settle: float
    publish_match_wait_for_nodes: tuple[str, ...]


def node_defaults() -> dict[str, Any]:
    """The defaults the table leaves to the node (``None`` in ``SPECS``): none."""
    return {}


def build(values: Mapping[str, Any]) -> Settings:
    """The node's settings from its parameter values (missing ones take their defaults); ``ValueError``
    "parameter <name> ..." for a bad value or combination."""
    values = dict(values)
    if "mff" in values:
        values["mff"] = mff_mode(values["mff"])
    v = resolve(SPECS, values)
    with parameter_errors():
        ga = GAConfig(**spec_kwargs(GAConfig, v)).validate()
        fitness = FitnessConfig(guide_sigmas=(v["guide_sigma"],), **spec_kwargs(FitnessConfig, v)).validate()
        ga, fitness = apply_preset(v["ga_preset"], ga, fitness)
        baseline = BaselineConfig(**spec_kwargs(BaselineConfig, v)).validate()
        target = TargetMotionConfig(**spec_kwargs(TargetMotionConfig, v)).validate()
    plain = {f.name: v[f.name] for f in fields(Settings) if f.name in v}  # the node-level settings: as given
    plain["publish_match_wait_for_nodes"] = tuple(n for n in v["publish_match_wait_for_nodes"] if n)
    return Settings(ga=ga, fitness=fitness, baseline=baseline, target=target, **plain)
