"""Every parameter of ``vs-servo`` in one table: name, default, range, description (no rclpy, no core).

The single source of every parameter (see ``vs_interfaces.params``): the core's ``control.ServoParams`` takes its
defaults and ranges from here; the node declares exactly these (with their descriptions and ranges) and builds its
settings with ``settings.build`` before anything runs. The README's table is generated from ``SPECS``.
Gains: the paper gives none; the defaults were tuned with ``python -m vs_analysis.tuning`` (see the README).
"""

from __future__ import annotations

from vs_interfaces.paper import E1_GOAL_C_PSI_M, E2_PERIODS_S, E2_SINUSOID_AMPLITUDE, E2_SINUSOID_Y, E2_SINUSOID_Z
from vs_interfaces.params import ParamSpec

#: What an estimate flagged invalid (or below ``fitness_threshold``) does: hold still, or be used anyway.
ON_INVALID = ("hold", "use")
#: Desired-hand-twist feed-forward: none (the paper), goal (Eq. 19's rate), goal_target (plus the target's twist).
FEEDFORWARD_MODES = ("none", "goal", "goal_target")

SPECS: tuple[ParamSpec, ...] = (
    # --- the control law, Eq. (10)-(11) --------------------------------------------------------------
    ParamSpec("k_pp", 1.2, "K_Pp of Eq. (10): position P gain [1/s]", 0.0, 20.0),
    ParamSpec("k_vp", 0.0, "K_Vp of Eq. (10): gain on the position-error rate (Eq. 7) [-]", 0.0, 5.0),
    ParamSpec(
        "k_po",
        2.4,
        "K_Po of Eq. (11): gain on the quaternion error vector [rad/s]; "
        "2*K_Pp makes the angle converge at the same rate as the position",
        0.0,
        40.0,
    ),
    ParamSpec("k_vo", 0.0, "K_Vo of Eq. (11): gain on the angular-velocity error (Eq. 8-9) [-]", 0.0, 5.0),
    ParamSpec(
        "rate_filter_tau",
        0.1,
        "time constant of the first-order low-pass on the pose-error rate of Eq. (7) [s]; 0 = off",
        0.0,
        5.0,
    ),
    ParamSpec(
        "rate_max_gap",
        0.2,
        "an error rate (Eq. 7) is only taken between estimates at most this far apart [s sim time]",
        0.0,
        10.0,
    ),
    # --- feed-forward (beyond the paper) -----------------------------------------------------------------
    ParamSpec(
        "feedforward",
        "none",
        "desired-hand-twist feed-forward added to Eq. (10)-(11) before the pseudo-inverse, from d/dt of "
        "Eq. (4): 'none' (the paper), 'goal' (the goal's analytic rate, Eq. 19), 'goal_target' (plus the "
        "target's twist estimated by vs-recognition, PoseEstimate.target_twist)",
        choices=FEEDFORWARD_MODES,
    ),
    ParamSpec(
        "max_target_speed",
        1.0,
        "a PoseEstimate.target_twist faster than this is implausible: ignored (goal term only) [m/s]",
        0.0,
        10.0,
    ),
    # --- lost target ------------------------------------------------------------------------------------
    ParamSpec(
        "fitness_threshold",
        0.5,
        "estimates with a lower fitness count as a lost target (about 0.9 is a good match; the paper: "
        "0.72-0.84 without MFF)",
        0.0,
        1.0,
    ),
    ParamSpec(
        "on_invalid",
        "hold",
        "what an estimate flagged invalid or below fitness_threshold does: hold (q_dot_d = 0, "
        "HOLDING_LOST_TARGET; the suite) or use (servo on it like on any other; the paper, whose servo "
        "always takes the GA's best individual); a stale estimate (estimate_timeout) always holds",
        choices=ON_INVALID,
    ),
    ParamSpec(
        "wait_for_valid",
        False,
        "hold still (q_dot_d = 0, WAITING) until the first estimate that is valid and at or above "
        "fitness_threshold, then servo as on_invalid says: the experiment starts once the recogniser has found "
        "the target (the paper preset; the paper never shows an acquisition)",
    ),
    ParamSpec(
        "estimate_timeout",
        0.2,
        "an estimate older than this (sim time, stamp vs clock) counts as a lost target [s]",
        0.0,
        10.0,
    ),
    # --- singularities, Eq. (12) ----------------------------------------------------------------------
    ParamSpec(
        "singularity_slowdown",
        17.0,
        "condition number of the 6x7 Jacobian above which motion towards the singularity slows "
        "down linearly (MoveIt Servo's lower threshold)",
        1.0,
        1e6,
    ),
    ParamSpec(
        "singularity_stop",
        30.0,
        "condition number at which motion towards the singularity stops (MoveIt Servo's hard stop)",
        1.0,
        1e6,
    ),
    ParamSpec(
        "damping",
        0.05,
        "largest damping factor lambda of the damped pseudo-inverse J^T (J J^T + lambda^2 I)^-1",
        0.0,
        1.0,
    ),
    ParamSpec("damping_sigma", 0.05, "smallest singular value of J below which the damping fades in", 0.0, 10.0),
    # --- joint limits ---------------------------------------------------------------------------------
    ParamSpec(
        "joint_velocity_limits",
        None,
        "per-joint |q_dot_d| limits [rad/s] (S1..W2), default the URDF's velocity limits; the whole "
        "vector is scaled so that its direction is kept",
        1e-3,
        100.0,
        length=7,
        kind="float_array",
    ),
    ParamSpec(
        "joint_limit_margin",
        0.1,
        "zone inside each joint position limit where motion towards the limit slows down [rad]",
        0.0,
        1.0,
    ),
    ParamSpec(
        "null_space_gain",
        1.0,
        "gain of the joint-limit avoidance in the null space of J (the redundant 7th DoF) [rad/s]; 0 = off",
        0.0,
        10.0,
    ),
    ParamSpec(
        "null_space_activation",
        0.8,
        "joint-limit avoidance acts beyond this fraction of each joint's half range",
        0.0,
        1.0,
        exclusive_max=True,
    ),
    ParamSpec("max_linear_speed", 0.3, "hand speed limit [m/s] (whole twist scaled, direction kept)", 0.0, 5.0),
    ParamSpec("max_angular_speed", 0.8, "hand angular speed limit [rad/s] (whole twist scaled)", 0.0, 10.0),
    # --- the goal ᶜᵈT_M(t) ------------------------------------------------------------------------------
    ParamSpec(
        "goal_mode",
        "constant",
        "servo goal: 'constant' (goal_c_psi_m), 'sinusoid' (Eq. 19) or 'topic' (/servo/goal)",
        choices=("constant", "sinusoid", "topic"),
    ),
    ParamSpec(
        "goal_c_psi_m",
        list(E1_GOAL_C_PSI_M),
        "constant goal c_psi_m = [x, y, z, eps1, eps2, eps3] of the marker in the desired camera "
        "frame [m, quaternion vector part]",
        -10.0,
        10.0,
        length=6,
    ),
    ParamSpec("goal_start_time", 0.0, "sim time at which the time-varying goal's t = 0 [s]", 0.0, 1e9),
    ParamSpec("sinusoid_amplitude", E2_SINUSOID_AMPLITUDE, "Eq. (19): amplitude of cd_x_M [m]", 0.0, 1.0),
    ParamSpec("sinusoid_period", E2_PERIODS_S[1], "Eq. (19): period T [s] (the paper uses 60, 40, 20)", 0.1, 1e4),
    ParamSpec("sinusoid_y", E2_SINUSOID_Y, "Eq. (19): cd_y_M [m]", -2.0, 2.0),
    ParamSpec("sinusoid_z", E2_SINUSOID_Z, "Eq. (19): cd_z_M [m]", 0.05, 5.0),
    # --- inputs -------------------------------------------------------------------------------------------
    ParamSpec(
        "joint_state_wait",
        0.5,
        "wall-clock wait for the frame joint state of an estimate that arrived first [s]; only a loaded "
        "machine ever waits (lockstep runs stay reproducible under load)",
        0.0,
        10.0,
    ),
    ParamSpec(
        "joint_state_tolerance",
        0.02,
        "without a frame joint state stamped exactly like the estimate, use the nearest /joint_states "
        "within this time [s]",
        0.0,
        1.0,
    ),
)

SPEC_BY_NAME = {s.name: s for s in SPECS}
DEFAULTS = {s.name: s.default for s in SPECS}
