"""Every parameter of ``vs-recognition`` in one table: name, default, range, description (no rclpy).

The node declares exactly these (with descriptions and constraints) and turns them into the cores'
configurations with ``to_settings()``, which raises ``ValueError`` naming the parameter (the node then
refuses to start, exit code 2).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from vs_interfaces.params import ParamSpec, check_values

from .baseline import BaselineConfig
from .fitness import INTERPOLATIONS, FitnessConfig
from .ga import DEFAULT_BOX_MAX, DEFAULT_BOX_MIN, GAConfig

ESTIMATORS = ("ga", "baseline")
MFF_VELOCITIES = ("previous", "mean")


_GA, _FIT, _BASE = GAConfig(), FitnessConfig(), BaselineConfig()

SPECS: tuple[ParamSpec, ...] = (
    # --- estimator and motion feed-forward -------------------------------------------------------------
    ParamSpec("estimator", "ga", "ga: the 1-Step GA (the paper); baseline: OpenCV colour segmentation -> "
              "centroids -> triangulation -> rigid fit, for comparison", choices=ESTIMATORS),
    ParamSpec("mff", True, "motion feed-forward (Eq. 1-3): shift every individual by J_M(q, psi_i) q_dot dt "
              "before each generation"),
    ParamSpec("mff_velocity", "previous", "previous: q(t_k-1), q_dot(t_k-1) from the frame joint state of "
              "the previous pair, Eq. (3) as printed; mean: q_dot = (q(t_k) - q(t_k-1)) / dt, J_M at "
              "q(t_k-1) (exact mean joint velocity of the interval)", choices=MFF_VELOCITIES),
    ParamSpec("mff_max_dt", 0.2, "frame interval above which MFF is skipped (linearisation too coarse) [s]",
              1e-4, 10.0),
    ParamSpec("joint_state_wait", 0.05, "wall-clock wait for a frame joint state that has not arrived yet "
              "before MFF is skipped for the pair [s]", 0.0, 5.0),
    ParamSpec("valid_threshold", 0.7, "an estimate is valid (usable for control) when its fitness reaches "
              "this", 0.0, 1.0),
    # --- the GA ----------------------------------------------------------------------------------------
    ParamSpec("population", _GA.population, "GA population size", 2, 100000),
    ParamSpec("seed", _GA.seed, "seed of the GA's random generator (runs are reproducible)", 0, 2**62),
    ParamSpec("box_min", list(DEFAULT_BOX_MIN), "search box, lower corner [x, y, z (m), eps1, eps2, eps3]",
              -10.0, 10.0, length=6),
    ParamSpec("box_max", list(DEFAULT_BOX_MAX), "search box, upper corner [x, y, z (m), eps1, eps2, eps3]",
              -10.0, 10.0, length=6),
    ParamSpec("elite", _GA.elite, "best individuals copied unchanged into the next generation", 0, 100000),
    ParamSpec("tournament", _GA.tournament, "tournament size of the selection", 1, 100000),
    ParamSpec("crossover_rate", _GA.crossover_rate, "probability that a child is a BLX-alpha blend", 0.0, 1.0),
    ParamSpec("blx_alpha", _GA.blx_alpha, "alpha of the BLX crossover", 0.0, 2.0),
    ParamSpec("mutation_rate", _GA.mutation_rate, "probability that a child is mutated", 0.0, 1.0),
    ParamSpec("gene_mutation_rate", _GA.gene_mutation_rate, "probability per gene of a Gaussian mutation "
              "(at least one gene)", 1e-6, 1.0),
    ParamSpec("sigma_min", _GA.sigma_min, "smallest mutation step, fraction of the box width (log-uniform "
              "between sigma_min and sigma_max per child)", 1e-9, 1.0),
    ParamSpec("sigma_max", _GA.sigma_max, "largest mutation step, fraction of the box width", 1e-9, 1.0),
    ParamSpec("pivot_rate", _GA.pivot_rate, "fraction of mutations that turn the model about one of its balls "
              "(hinge or random axis) instead", 0.0, 1.0),
    ParamSpec("pivot_angle", _GA.pivot_angle, "angle scale of the pivot mutation at sigma_max [rad]",
              1e-6, float(np.pi)),
    ParamSpec("ray_rate", _GA.ray_rate, "fraction of mutations that slide the position along the ray from one "
              "optical centre (repairs a wrong depth, keeps that camera's match)", 0.0, 1.0),
    ParamSpec("ray_scale", _GA.ray_scale, "relative step scale of the ray mutation at sigma_max", 1e-6, 1.0),
    ParamSpec("hinge_sweep", _GA.hinge_sweep, "children that turn the best about the line through its two "
              "matched balls, all round, when the third ball is lost (0 = off)", 0, 100000),
    ParamSpec("hinge_match", list(_GA.hinge_match), "[lost, matched]: per-ball match below / above which a ball "
              "counts as lost / matched for the hinge sweep", 0.0, 1.0, length=2),
    ParamSpec("reseed_threshold", _GA.reseed_threshold, "best fitness below which the target counts as lost",
              0.0, 1.0),
    ParamSpec("reseed_patience", _GA.reseed_patience, "frames below reseed_threshold before re-seeding starts",
              1, 100000),
    ParamSpec("reseed_fraction", _GA.reseed_fraction, "fraction of the children replaced by uniform samples "
              "over the search box while lost", 0.0, 1.0),
    # --- the model and fitness -------------------------------------------------------------------------
    ParamSpec("samples_inner", _FIT.samples_inner, "sample points on each ball's disc", 1, 1024),
    ParamSpec("samples_outer", _FIT.samples_outer, "sample points in the strip around each ball", 0, 1024),
    ParamSpec("inner_radii", list(_FIT.inner_radii), "inner region [from, to] in apparent ball radii",
              0.0, 1.0, length=2),
    ParamSpec("outer_radii", list(_FIT.outer_radii), "surrounding strip [from, to] in apparent ball radii",
              1.0, 5.0, length=2),
    ParamSpec("chroma_tolerance", _FIT.chroma_tolerance, "chromaticity distance at which the colour score "
              "reaches 0", 0.01, 1.0),
    ParamSpec("dark_level", _FIT.dark_level, "R+G+B below which the colour score fades out", 1.0, 765.0),
    ParamSpec("outer_weight", _FIT.outer_weight, "penalty weight of the strip", 0.0, 10.0),
    ParamSpec("interpolation", _FIT.interpolation, "how samples read the score maps",
              choices=tuple(sorted(INTERPOLATIONS))),
    ParamSpec("guide_sigma", _FIT.guide_sigmas[0], "blur of the coarse guide that steers the search "
              "[px at 320 px width, scaled with the image]", 0.5, 200.0),
    ParamSpec("guide_weight", _FIT.guide_weight, "weight of the coarse guide in the GA's selection (0 = off)",
              0.0, 10.0),
    ParamSpec("guide_downsample", _FIT.guide_downsample, "reduction of the guide maps [at 320 px width, "
              "scaled with the image]", 1, 16),
    # --- the baseline ----------------------------------------------------------------------------------
    ParamSpec("baseline_hue_tolerance", _BASE.hue_tolerance, "baseline: hue window around each ball's hue "
              "[deg]", 1.0, 60.0),
    ParamSpec("baseline_min_saturation", _BASE.min_saturation, "baseline: minimum HSV saturation", 0, 255),
    ParamSpec("baseline_min_value", _BASE.min_value, "baseline: minimum HSV value", 0, 255),
    ParamSpec("baseline_min_area", _BASE.min_area, "baseline: minimum blob area [px]", 1, 1000000),
    ParamSpec("baseline_max_epipolar", _BASE.max_epipolar, "baseline: max abs(v_left - v_right) of a ball [px]",
              0.01, 100.0),
    ParamSpec("baseline_max_residual", _BASE.max_residual, "baseline: max RMS residual of the rigid fit [m]",
              1e-5, 1.0),
    # --- node ------------------------------------------------------------------------------------------
    ParamSpec("debug_image", False, "publish the left image with the estimated model drawn in "
              "(TOPICS.recognition_debug)"),
    ParamSpec("opencv_threads", 1, "OpenCV worker threads (1: the GA runs on one core, as measured)", 1, 64),
    ParamSpec("tf", True, "publish the estimate on /tf as camera -> marker_estimate (stamped like the estimate)"),
)
SPEC_BY_NAME = {s.name: s for s in SPECS}
DEFAULTS = {s.name: s.default for s in SPECS}


@dataclass(frozen=True)
class Settings:
    estimator: str
    mff: bool
    mff_velocity: str
    mff_max_dt: float
    joint_state_wait: float
    valid_threshold: float
    ga: GAConfig
    fitness: FitnessConfig
    baseline: BaselineConfig
    debug_image: bool
    opencv_threads: int


def check(values: dict[str, Any]) -> dict[str, Any]:
    """Check each value against its spec; ``ValueError`` names the parameter. Returns clean values."""
    return check_values(SPECS, values)


def to_settings(values: dict[str, Any]) -> Settings:
    v = dict(DEFAULTS)
    v.update(check(values))
    try:
        ga = GAConfig(
            population=v["population"], box_min=tuple(v["box_min"]), box_max=tuple(v["box_max"]), elite=v["elite"],
            tournament=v["tournament"], crossover_rate=v["crossover_rate"], blx_alpha=v["blx_alpha"],
            mutation_rate=v["mutation_rate"], gene_mutation_rate=v["gene_mutation_rate"],
            sigma_max=v["sigma_max"], sigma_min=v["sigma_min"], pivot_rate=v["pivot_rate"],
            pivot_angle=v["pivot_angle"], ray_rate=v["ray_rate"], ray_scale=v["ray_scale"],
            hinge_sweep=v["hinge_sweep"], hinge_match=tuple(v["hinge_match"]),
            reseed_threshold=v["reseed_threshold"],
            reseed_patience=v["reseed_patience"], reseed_fraction=v["reseed_fraction"], seed=v["seed"],
        ).validate()
        fitness = FitnessConfig(
            samples_inner=v["samples_inner"], samples_outer=v["samples_outer"],
            inner_radii=tuple(v["inner_radii"]), outer_radii=tuple(v["outer_radii"]),
            chroma_tolerance=v["chroma_tolerance"], dark_level=v["dark_level"], outer_weight=v["outer_weight"],
            interpolation=v["interpolation"], guide_sigmas=(v["guide_sigma"],), guide_weight=v["guide_weight"],
            guide_downsample=v["guide_downsample"],
        ).validate()
        baseline = BaselineConfig(
            hue_tolerance=v["baseline_hue_tolerance"], min_saturation=v["baseline_min_saturation"],
            min_value=v["baseline_min_value"], min_area=v["baseline_min_area"],
            max_epipolar=v["baseline_max_epipolar"], max_residual=v["baseline_max_residual"],
        ).validate()
    except ValueError as exc:
        raise ValueError(f"parameters: {exc}") from None
    return Settings(estimator=v["estimator"], mff=v["mff"], mff_velocity=v["mff_velocity"],
                    mff_max_dt=v["mff_max_dt"], joint_state_wait=v["joint_state_wait"],
                    valid_threshold=v["valid_threshold"], ga=ga, fitness=fitness, baseline=baseline,
                    debug_image=v["debug_image"], opencv_threads=v["opencv_threads"])


def markdown_table() -> str:
    """The parameter table for the README."""
    rows = ["| parameter | default | constraints | description |", "|---|---|---|---|"]
    for s in SPECS:
        d = s.default
        d = str(d).lower() if isinstance(d, bool) else d
        rows.append(f"| `{s.name}` | `{d}` | {s.constraints} | {s.description} |")
    return "\n".join(rows)
