"""GA presets (no rclpy): ``paper`` -- the plain 1-Step GA of the paper and its references -- and ``suite`` --
the suite's GA with its image-reading search aids, kept as our improvement.

``paper``: selection, crossover, mutation and elitism, one generation per frame; nothing but the scalar
fitness F of each individual reaches the GA. Off: the coarse guide (a blurred colour-score map read in
selection, ``guide_weight``), the pivot mutation (turns about the model's balls, ``pivot_rate``), the ray
mutation (slides along a camera's ray, ``ray_rate``), the hinge sweep (reads the per-ball match,
``hinge_sweep``), re-seeding (immigrants while the target is lost, ``reseed_fraction``) and the restart of a
stalled start (``restart_patience``): none of them in the paper.

``suite``: every operator at its ``GAConfig`` / ``FitnessConfig`` default.

The operators each preset uses and where they come from: ``vs_recognition/README.md`` ("GA presets").
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any

from .fitness import FitnessConfig
from .ga import GAConfig
from .params import GA_PRESETS  # noqa: F401 (re-exported; the parameter table's choices)

#: What ``paper`` turns off: parameter name -> (config it belongs to, value in the paper preset, what it is).
PAPER_OFF: dict[str, tuple[str, Any, str]] = {
    "guide_weight": ("fitness", 0.0, "the coarse guide (a blurred colour-score map read in selection)"),
    "pivot_rate": ("ga", 0.0, "the pivot mutation (turns the model about one of its balls)"),
    "ray_rate": ("ga", 0.0, "the ray mutation (slides the model along a camera's ray)"),
    "hinge_sweep": ("ga", 0, "the hinge sweep (reads the per-ball match of the best)"),
    "reseed_fraction": ("ga", 0.0, "re-seeding while the target is lost (immigrants)"),
    "restart_patience": ("ga", 0, "restarting a fresh population that has stopped improving"),
}


def check_preset(name: str) -> str:
    if name not in GA_PRESETS:
        raise ValueError(f"ga_preset must be one of {', '.join(GA_PRESETS)}, got {name!r}")
    return name


def apply(
    name: str, ga: GAConfig = GAConfig(), fitness: FitnessConfig = FitnessConfig()
) -> tuple[GAConfig, FitnessConfig]:
    """The configurations of preset ``name`` built on ``ga`` / ``fitness``.

    ``paper`` refuses (``ValueError`` naming the parameter) an extra that was set to something other than
    its suite default or its paper value: that would be a GA that is neither preset."""
    check_preset(name)
    if name == "suite":
        return ga.validate(), fitness.validate()
    ga_kw: dict[str, Any] = {}
    fit_kw: dict[str, Any] = {}
    suite = {"ga": GAConfig(), "fitness": FitnessConfig()}
    given = {"ga": ga, "fitness": fitness}
    for param, (which, off, what) in PAPER_OFF.items():
        v = getattr(given[which], param)
        if v != getattr(suite[which], param) and v != off:
            raise ValueError(
                f"{param}: ga_preset 'paper' has no {what}; got {param}={v!r} "
                f"(use ga_preset:=suite, or leave {param} at its default)"
            )
        (ga_kw if which == "ga" else fit_kw)[param] = off
    return replace(ga, **ga_kw).validate(), replace(fitness, **fit_kw).validate()


def configs(name: str, **ga_kw: Any) -> tuple[GAConfig, FitnessConfig]:
    """Shorthand for benchmarks and tests: preset ``name`` on ``GAConfig(**ga_kw)`` and the default fitness."""
    return apply(name, GAConfig(**ga_kw), FitnessConfig())


def uses_image_extras(ga: GAConfig, fitness: FitnessConfig) -> list[str]:
    """The names of the image-reading (or non-paper) extras a configuration has switched on."""
    given = {"ga": ga, "fitness": fitness}
    return [p for p, (which, off, _) in PAPER_OFF.items() if getattr(given[which], p) != off]
