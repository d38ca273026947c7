"""Every parameter of ``vs-recognition`` in one table: name, default, range, description (no rclpy, no core).

The single source of every parameter (see ``vs_interfaces.params``): the cores' configurations
(``GAConfig``, ``FitnessConfig``, ``BaselineConfig``, ``TargetMotionConfig``) take their defaults and ranges
from here; the node declares exactly these (with descriptions and constraints) and builds its settings with
``settings.build``, which raises ``ValueError`` naming the parameter (the node then refuses to start, exit
code 2). The README's table is generated from ``SPECS``. The motion feed-forward modes and the values accepted
for them (``MFF_MODES``, ``MFF_ALIASES``, ``mff_mode``) are defined here and only here (vs-run's scenario key
``mff`` takes them too).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from vs_interfaces import params as shared
from vs_interfaces.params import ParamSpec

#: Motion feed-forward before each generation (``mff``): off; hand = Eq. (2)-(3); hand_target = Eq. (1) in full.
MFF_MODES = ("off", "hand", "hand_target")
ESTIMATORS = ("ga", "baseline")
MFF_VELOCITIES = ("previous", "mean")
GA_PRESETS = ("suite", "paper")  # see presets.py
INTERPOLATIONS = ("bilinear", "nearest")  # how samples read the score maps (fitness.INTERPOLATIONS: the cv2 flags)
#: Default search box: the working range of the experiments (0.6-1.6 m deep, the marker centre within
#: the 38° field of view at 1 m, tilts up to about ±40°).
DEFAULT_BOX_MIN = (-0.35, -0.30, 0.60, -0.35, -0.35, -0.35)
DEFAULT_BOX_MAX = (0.35, 0.30, 1.60, 0.35, 0.35, 0.35)
#: Old boolean values of ``mff`` (before the modes) still accepted: true = hand, false = off.
MFF_ALIASES: dict[Any, str] = {True: "hand", False: "off", "on": "hand", "true": "hand", "false": "off"}


def mff_mode(value: Any) -> Any:
    """``mff`` with its aliases resolved (true / on -> hand, false -> off); other values unchanged."""
    if isinstance(value, (bool, str)):
        return MFF_ALIASES.get(value, value)
    return value


SPECS: tuple[ParamSpec, ...] = (
    # --- estimator and motion feed-forward -------------------------------------------------------------
    ParamSpec(
        "estimator",
        "ga",
        "ga: the 1-Step GA (the paper); baseline: OpenCV colour segmentation -> "
        "centroids -> triangulation -> rigid fit, for comparison",
        choices=ESTIMATORS,
    ),
    ParamSpec(
        "mff",
        "hand",
        "motion feed-forward before each generation: off; hand = Eq. (2)-(3), shift every "
        "individual by J_M(q, psi_i) q_dot dt (the paper); hand_target = Eq. (1) in full, plus "
        "J_N(psi_i) w_phi_dot_m dt with the target twist estimated by the recogniser (true/false are "
        "accepted for hand/off)",
        choices=MFF_MODES,
    ),
    ParamSpec(
        "mff_velocity",
        "previous",
        "previous: q(t_k-1), q_dot(t_k-1) from the frame joint state of "
        "the previous pair, Eq. (3) as printed; mean: q_dot = (q(t_k) - q(t_k-1)) / dt, J_M at "
        "q(t_k-1) (exact mean joint velocity of the interval)",
        choices=MFF_VELOCITIES,
    ),
    ParamSpec(
        "mff_max_dt", 0.2, "frame interval above which MFF is skipped (linearisation too coarse) [s]", 1e-4, 10.0
    ),
    ParamSpec(
        "joint_state_wait",
        0.05,
        "wall-clock wait for a frame joint state that has not arrived yet before MFF is skipped for the pair [s]",
        0.0,
        5.0,
    ),
    ParamSpec(
        "valid_threshold", 0.7, "an estimate is valid (usable for control) when its fitness reaches this", 0.0, 1.0
    ),
    # --- target-motion estimation (vs_recognition/target_motion.py) -------------------------------------
    ParamSpec(
        "target_sigma_position",
        0.001,
        "target-motion Kalman filter: measurement noise std of the marker position in world [m]",
        1e-6,
        1.0,
    ),
    ParamSpec(
        "target_sigma_rotation",
        0.0025,
        "target-motion Kalman filter: measurement noise std of the marker rotation vector [rad]",
        1e-6,
        3.0,
    ),
    ParamSpec(
        "target_q_linear",
        1.1e-6,
        "target-motion Kalman filter: spectral density of the white linear acceleration [m^2/s^3]",
        1e-12,
        100.0,
    ),
    ParamSpec(
        "target_q_angular",
        6.25e-6,
        "target-motion Kalman filter: spectral density of the white angular acceleration [rad^2/s^3]",
        1e-12,
        100.0,
    ),
    ParamSpec(
        "target_max_gap",
        0.2,
        "no valid estimate for longer than this: the target is lost and the filter resets [s]",
        1e-3,
        10.0,
    ),
    ParamSpec("target_min_updates", 10, "valid estimates before the target twist is published", 1, 100000),
    ParamSpec(
        "target_converged_linear_std",
        0.01,
        "the target twist is published once the std of its linear part is below this [m/s]",
        1e-6,
        10.0,
    ),
    ParamSpec(
        "target_converged_angular_std", 0.05, "... and the std of its angular part below this [rad/s]", 1e-6, 10.0
    ),
    ParamSpec(
        "target_max_mean_nis",
        18.0,
        "... and while the running mean of the filter's "
        "normalised innovation squared (6 dof, expected 6) is at most this",
        1.0,
        1e6,
    ),
    ParamSpec(
        "target_twist_shrinkage",
        3.0,
        "the published (fed-forward) target twist is the filter's, each part v (linear, angular) scaled by "
        "max(0, 1 - k / (v^T P_v^-1 v)): a still target's noise is fed forward as ~nothing; 0 = off",
        0.0,
        1000.0,
    ),
    ParamSpec(
        "publish_match_timeout",
        5.0,
        "before its first estimate, wait until its publishers have matched every subscriber the graph shows "
        "(a respawned node joins a running graph: what it publishes before that is lost), at most this many "
        "wall-clock seconds [s]",
        0.0,
        3600.0,
    ),
    ParamSpec(
        "publish_match_settle",
        0.5,
        "when it joins a running graph (its first stereo pair is stamped after 0), the matches must also hold "
        "this long with no new subscriber appearing: the graph may not show every reader yet [s]",
        0.0,
        60.0,
    ),
    ParamSpec(
        "publish_match_wait_for_nodes",
        [""],
        "before its first estimate, also wait (within publish_match_timeout) until the graph shows each of these "
        "nodes subscribing to every topic it publishes (estimate, markers, tf) and its publishers matched them "
        "(vs-run lists its recorder, vs_record, when it records every topic: a joining node's discovery can take "
        "longer than publish_match_settle to show a reader)",
    ),
    # --- the GA ----------------------------------------------------------------------------------------
    ParamSpec(
        "ga_preset",
        "suite",
        "suite: the suite's GA (coarse guide, pivot/ray mutations, hinge sweep, "
        "re-seeding); paper: the plain 1-Step GA of the paper (selection, crossover, mutation, elitism; "
        "only the fitness reads the images), see README 'GA presets'",
        choices=GA_PRESETS,
    ),
    ParamSpec("population", 100, "GA population size", 2, 100000),
    ParamSpec("seed", 0, "seed of the GA's random generator (runs are reproducible)", 0, 2**62),
    ParamSpec(
        "box_min",
        list(DEFAULT_BOX_MIN),
        "search box, lower corner [x, y, z (m), eps1, eps2, eps3] (z beyond 0.2 m: the marker in front of the "
        "cameras; each eps strictly inside (-1, 1)); below box_max in each element",
        (-10.0, -10.0, 0.2, -1.0, -1.0, -1.0),
        (10.0, 10.0, 10.0, 1.0, 1.0, 1.0),
        length=6,
        exclusive_min=(False, False, True, True, True, True),
        exclusive_max=(False, False, False, True, True, True),
    ),
    ParamSpec(
        "box_max",
        list(DEFAULT_BOX_MAX),
        "search box, upper corner [x, y, z (m), eps1, eps2, eps3] (each eps strictly inside (-1, 1))",
        (-10.0, -10.0, -10.0, -1.0, -1.0, -1.0),
        (10.0, 10.0, 10.0, 1.0, 1.0, 1.0),
        length=6,
        exclusive_min=(False, False, False, True, True, True),
        exclusive_max=(False, False, False, True, True, True),
    ),
    ParamSpec(
        "initial_population",
        "box",
        "the GA's first population: box (uniform over the search box: the marker is found from nothing) or start "
        "(uniform within start_half_width of start_c_psi_m, the experiment's stated start pose, as every experiment "
        "of the paper starts; re-seeding and restarts still draw from the whole box; a respawned node starts round "
        "it again, wherever the hand has moved since)",
        choices=("box", "start"),
    ),
    ParamSpec(
        "start_c_psi_m",
        [],
        "the experiment's stated start pose c_psi_m(0) [x, y, z (m), eps1, eps2, eps3] (the scenario's, from the "
        "paper's Sec. 4.3) that initial_population start draws round; empty: none stated",
        -10.0,
        10.0,
        lengths=(0, 6),
        kind="float_array",
    ),
    ParamSpec(
        "start_half_width",
        [0.02, 0.02, 0.032, 0.04, 0.04, 0.04],
        "half widths of the first population's box round start_c_psi_m [x, y, z (m), eps1, eps2, eps3]: the stated "
        "start known to about a ball's radius (25 mm) and 4.6 deg; from a wider start the plain GA can settle on a "
        "false pose (benchmarks/results/paper_start_width_*.json)",
        1e-6,
        1.0,
        length=6,
    ),
    ParamSpec("elite", 5, "best individuals copied unchanged into the next generation", 0, 100000),
    ParamSpec("tournament", 4, "tournament size of the selection", 1, 100000),
    ParamSpec("crossover_rate", 0.7, "probability that a child is a BLX-alpha blend", 0.0, 1.0),
    ParamSpec("blx_alpha", 0.3, "alpha of the BLX crossover", 0.0, 2.0),
    ParamSpec("mutation_rate", 0.9, "probability that a child is mutated", 0.0, 1.0),
    ParamSpec("gene_mutation_rate", 0.5, "probability per gene of a Gaussian mutation (at least one gene)", 1e-6, 1.0),
    ParamSpec(
        "sigma_min",
        2e-4,
        "smallest mutation step, fraction of the box width (log-uniform between sigma_min and sigma_max per child)",
        1e-9,
        1.0,
    ),
    ParamSpec("sigma_max", 0.2, "largest mutation step, fraction of the box width", 1e-9, 1.0),
    ParamSpec(
        "pivot_rate",
        0.5,
        "fraction of mutations that turn the model about one of its balls (hinge or random axis) instead",
        0.0,
        1.0,
    ),
    ParamSpec("pivot_angle", 0.6, "angle scale of the pivot mutation at sigma_max [rad]", 1e-6, float(np.pi)),
    ParamSpec(
        "ray_rate",
        0.15,
        "fraction of mutations that slide the position along the ray from one "
        "optical centre (repairs a wrong depth, keeps that camera's match)",
        0.0,
        1.0,
    ),
    ParamSpec("ray_scale", 0.2, "relative step scale of the ray mutation at sigma_max", 1e-6, 1.0),
    ParamSpec(
        "hinge_sweep",
        16,
        "children that turn the best about the line through its two "
        "matched balls, all round, when the third ball is lost (0 = off)",
        0,
        100000,
    ),
    ParamSpec(
        "hinge_match",
        [0.3, 0.7],
        "[lost, matched]: per-ball match below / above which a ball counts as lost / matched for the hinge sweep",
        0.0,
        1.0,
        length=2,
        increasing=True,
    ),
    ParamSpec("reseed_threshold", 0.5, "best fitness below which the target counts as lost", 0.0, 1.0),
    ParamSpec("reseed_patience", 3, "frames below reseed_threshold before re-seeding starts", 1, 100000),
    ParamSpec(
        "reseed_patience_start",
        3,
        "the same before the best fitness has first reached reseed_threshold (a fresh, random population); "
        "90 acquired faster on still E1 pairs but stalled two graph-test starts, see vs_recognition/ga.py",
        1,
        100000,
    ),
    ParamSpec(
        "reseed_fraction",
        0.5,
        "fraction of the children replaced by uniform samples over the search box while lost",
        0.0,
        1.0,
    ),
    ParamSpec(
        "restart_patience",
        45,
        "frames without progress after which a start that has never reached reseed_threshold begins afresh (0 = never)",
        0,
        100000,
    ),
    # --- the model and fitness -------------------------------------------------------------------------
    ParamSpec("samples_inner", 128, "sample points on each ball's disc", 1, 1024),
    ParamSpec("samples_outer", 128, "sample points in the strip around each ball", 0, 1024),
    ParamSpec(
        "inner_radii",
        [0.8, 0.98],
        "inner region [from, to] in apparent ball radii",
        0.0,
        1.0,
        length=2,
        increasing=True,
    ),
    ParamSpec(
        "outer_radii",
        [1.02, 1.2],
        "surrounding strip [from, to] in apparent ball radii",
        1.0,
        5.0,
        length=2,
        increasing=True,
    ),
    ParamSpec("chroma_tolerance", 0.30, "chromaticity distance at which the colour score reaches 0", 0.01, 1.0),
    ParamSpec("dark_level", 90.0, "R+G+B below which the colour score fades out", 1.0, 765.0),
    ParamSpec("outer_weight", 1.0, "penalty weight of the strip", 0.0, 10.0),
    ParamSpec(
        "silhouette",
        "ellipse",
        "each ball's outline in the model: ellipse (the exact perspective "
        "silhouette of a sphere) or circle (the small-angle disc fx*r/z at the projected centre)",
        choices=("ellipse", "circle"),
    ),
    ParamSpec("interpolation", "bilinear", "how samples read the score maps", choices=INTERPOLATIONS),
    ParamSpec(
        "self_occlusion",
        "balls_rods",
        "what of its own marker the model lets hide a ball's samples: balls (a nearer ball's silhouette: the "
        "hidden samples read the nearer ball's colour), balls_rods (also the grey rods that join the balls to the "
        "centre, where one runs in front of a ball: those samples read nothing) or none",
        choices=("balls_rods", "balls", "none"),
    ),
    ParamSpec(
        "guide_sigma",
        16.0,
        "blur of the coarse guide that steers the search [px at 320 px width, scaled with the image]",
        0.5,
        200.0,
    ),
    ParamSpec("guide_weight", 0.5, "weight of the coarse guide in the GA's selection (0 = off)", 0.0, 10.0),
    ParamSpec("guide_downsample", 8, "reduction of the guide maps [at 320 px width, scaled with the image]", 1, 16),
    # --- the baseline ----------------------------------------------------------------------------------
    ParamSpec("baseline_hue_tolerance", 15.0, "baseline: hue window around each ball's hue [deg]", 1.0, 60.0),
    ParamSpec("baseline_min_saturation", 120, "baseline: minimum HSV saturation", 0, 255),
    ParamSpec("baseline_min_value", 60, "baseline: minimum HSV value", 0, 255),
    ParamSpec("baseline_min_area", 6, "baseline: minimum blob area [px]", 1, 1000000),
    ParamSpec("baseline_max_epipolar", 2.0, "baseline: max abs(v_left - v_right) of a ball [px]", 0.01, 100.0),
    ParamSpec("baseline_max_residual", 0.01, "baseline: max RMS residual of the rigid fit [m]", 1e-5, 1.0),
    # --- node ------------------------------------------------------------------------------------------
    ParamSpec(
        "debug_image", False, "publish the left image with the estimated model drawn in (TOPICS.recognition_debug)"
    ),
    ParamSpec("opencv_threads", 1, "OpenCV worker threads (1: the GA runs on one core, as measured)", 1, 64),
    ParamSpec("tf", True, "publish the estimate on /tf as camera -> marker_estimate (stamped like the estimate)"),
    ParamSpec(
        "markers",
        False,
        "publish /recognition/markers (visualization_msgs/MarkerArray in frame camera): the "
        "model at the estimate, the GA population coloured by fitness with the elite, the MFF prediction; "
        "and the debug image of the right camera too when debug_image is on (vs-run scenarios turn it on)",
    ),
)
SPEC_BY_NAME = {s.name: s for s in SPECS}
DEFAULTS = {s.name: s.default for s in SPECS}


def markdown_table() -> str:
    """The parameter table for the README."""
    return shared.markdown_table(SPECS)
