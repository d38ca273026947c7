"""Every parameter of ``vs-sim`` in one table: name, default, range, description (no rclpy, no core).

The single source of every parameter (see ``vs_interfaces.params``): ``core.SimConfig`` (and the renderer's
``ImageEffects``, ``MotionBlur``) take their defaults and ranges from here; the node declares exactly these
(descriptions and ranges included) and builds its settings with ``settings.build``, which raises ``ValueError``
naming the parameter ("refusing to start", exit code 2). The README's table is generated from ``SPECS``.
A leaf: it imports nothing of vs_sim and no robot model (``velocity_limits`` defaults to the URDF's: the node
fills it in).
"""

from __future__ import annotations

from typing import Any

from vs_interfaces.camera import DISTORTION_MODELS, NO_DISTORTION
from vs_interfaces.contract import CAMERA_FPS, CAMERA_HEIGHT, CAMERA_HFOV_DEG, CAMERA_WIDTH, Q_E0, STEREO_BASELINE
from vs_interfaces.paper import E1_START_C_PSI_M
from vs_interfaces.params import ParamSpec

CLOCK_MODES = ("lockstep", "realtime")
#: What ``hide_interval`` can hide: the whole marker (balls, rods, hub) or one ball.
#: How the floor is drawn (render_floor): painted = no floor geometry in the render, the StereoCamera paints its
#: pixels (vs_sim.camera.PaintedFloor, fastest); tiled = vs_sim.scene.floor_visual quads; box = GEOM_BOX.
FLOOR_MODES = ("painted", "tiled", "box")
HIDE_TARGETS = ("marker", "red", "green", "blue")
RIG_MODELS = ("ideal", "paper")
#: What ``rig:=paper`` switches on, for each rig_* parameter not given at start (sources in vs_sim/README.md).
RIG_PAPER: dict[str, Any] = {
    "rig_stereo_error": (0.001, -0.0005, 0.0, 0.0, 0.003, 0.001),  # 1 mm, 0.2 deg: a hand calibration
    "rig_focal_error": 0.005,  # 0.5 % of f: a zoom lens at its wide stop
    "rig_hand_eye_offset": (0.002, 0.002, -0.003, 0.003, -0.002, 0.0),  # a few mm, 0.2 deg
    "rig_mount_frequency": 32.0,  # a bracket stiff enough that the loop holds (results/rig_mount_stability.json)
    "rig_interlace": True,  # Sony CCD-TRV86: NTSC, interlaced
    "rig_latency_jitter": 0.010,  # image capture to pose: 30 ms nominal, frame grabber and OS jitter
    "rig_encoder_resolution": 1e-4,  # not given for the PA-10: an assumed 16-bit count after the gear
}

#: What ``realistic:=true`` switches on, for each parameter not given at start (sources in vs_sim/README.md).
REALISTIC: dict[str, Any] = {
    "exposure_time": 1.0 / 60.0,  # NTSC camcorder in auto mode: one field
    "image_noise_std": 2.0,  # read noise [grey levels]
    "shot_noise": 0.02,  # variance per grey level: std 2 at a bright ball (200)
    "distortion_coeffs": (-0.05, 0.0, 0.0, 0.0, 0.0),  # mild barrel: -0.9 % at the corners of the 38 deg view
    "right_camera_gain": (1.04, 1.0, 0.96),  # the right camera a little warmer than the left
    "brightness_amplitude": 0.1,
}
REALISTIC_NOISE_STD = REALISTIC["image_noise_std"]
REALISTIC_BRIGHTNESS_AMPLITUDE = REALISTIC["brightness_amplitude"]
#: The servo amplifier's gain scales (vs_sim.amplifier explains the values; tests/unit/test_sim_amplifier.py
#: measures the step responses).
DEFAULT_KP_SCALE = 0.35
DEFAULT_KI_SCALE = 12.0


SPECS: tuple[ParamSpec, ...] = (
    # --- clock ---------------------------------------------------------------------------------------------
    ParamSpec(
        "clock_mode",
        "lockstep",
        "lockstep: physics advances to the next frame only after the command answering the current "
        "frame (or lockstep_timeout); realtime: physics paced to the wall clock, commands applied on "
        "arrival",
        choices=CLOCK_MODES,
    ),
    ParamSpec(
        "physics_rate",
        1200,
        "physics step rate [Hz]; camera_fps and joint_state_rate must divide it "
        "(1 kHz does not divide into 30 fps frames)",
        100.0,
        20000.0,
    ),
    ParamSpec("camera_fps", CAMERA_FPS, "stereo frame rate [Hz] (the paper's cameras: 30 fps)", 1.0, 240.0),
    ParamSpec(
        "joint_state_rate",
        CAMERA_FPS,
        "rate of /joint_states [Hz] (must divide physics_rate; default: the frame rate, each sample stamped "
        "like its frame); in realtime also the rate of /clock and of the physics pacing",
        1.0,
        20000.0,
    ),
    ParamSpec(
        "command_latency",
        0.030,
        "lockstep: a command answering frame t_k is applied at t_k + this "
        "[s sim time] (the paper's image-to-pose time)",
        0.0,
        1.0,
    ),
    ParamSpec(
        "lockstep_overlap",
        True,
        "lockstep: after publishing frame t_k, step the physics up to t_k + command_latency (what the command "
        "answering frame k cannot change) while recognition and servo compute, instead of after the command "
        "arrives; the same messages either way",
    ),
    ParamSpec(
        "command_timeout",
        0.100,
        "a command older than this (sim time since its stamp) is replaced by q_dot_d = 0 [s]",
        0.001,
        10.0,
    ),
    ParamSpec(
        "lockstep_timeout",
        1.0,
        "lockstep: wall-clock wait for the command answering a frame (or the "
        "marker pose of a frame, marker_source:=topic) before proceeding with q_dot_d = 0 (counted, "
        "logged) [s]",
        0.01,
        3600.0,
    ),
    ParamSpec(
        "startup_republish_period",
        1.0,
        "lockstep: frame 0 is published again every this many "
        "wall-clock seconds until the first command answers it (nodes may start later) [s]",
        0.05,
        60.0,
    ),
    ParamSpec(
        "startup_settle",
        0.5,
        "before frame 0 (both clock modes; in realtime sim time starts then), wait until every subscriber "
        "the graph shows on each of the sim's topics is matched, and has stayed so for this many wall-clock "
        "seconds (so a recorder started first misses nothing and runs record the same messages; vs-run sets "
        "3 s; 0 = start at once) [s]",
        0.0,
        60.0,
    ),
    ParamSpec(
        "startup_wait_for_nodes",
        [""],
        "node names that must be in the graph before the startup_settle period starts (both clock modes; "
        "vs-run lists the recorder and every node of the scenario)",
    ),
    ParamSpec(
        "lockstep_hold_for_nodes",
        [""],
        "lockstep: after the start, hold the sim (no step, no command timeout) while any of these nodes is "
        "absent from the graph, and re-publish the awaited frame when they are back (vs-run lists its "
        "vs_run_recorder_matched node and removes it while it respawns a node, until the recorder has matched "
        "the new node's publishers)",
    ),
    ParamSpec(
        "startup_timeout",
        20.0,
        "start anyway after this many wall-clock seconds of waiting for the graph to settle (logged) [s]",
        0.0,
        3600.0,
    ),
    ParamSpec("duration", 0.0, "stop after this much sim time and exit (0 = run until shut down) [s]", 0.0, 1e7),
    ParamSpec(
        "state_file",
        "",
        "write the simulator's state (vs_sim.resume) to this file at every frame and, when it exists at the "
        "start, go on from it: sim time, arm and commands as they were at its last frame (vs-run sets it for a "
        "sim with respawn: true); empty = off",
    ),
    # --- cameras ---------------------------------------------------------------------------------------
    ParamSpec("image_width", CAMERA_WIDTH, "image width [px]", 16, 4096),
    ParamSpec("image_height", CAMERA_HEIGHT, "image height [px]", 16, 4096),
    ParamSpec("hfov_deg", CAMERA_HFOV_DEG, "horizontal field of view [deg] (CCD-TRV86: 38)", 1.0, 179.0),
    ParamSpec("baseline", STEREO_BASELINE, "stereo baseline between the optical centres [m]", 0.001, 2.0),
    ParamSpec("render_rods", True, "draw the marker's thin grey rods from the centre to the balls"),
    ParamSpec(
        "render_robot",
        False,
        "with marker_source:=topic, draw the two-wheeled robot under the marker it "
        "carries (placed at w_T_m R_T_M^-1; visual only). Off by default: the robot model's mast stands "
        "in front of the green ball, which then is not seen",
    ),
    ParamSpec("render_room", False, "draw the walls of a 10 m room (background not white; ~2x render time)"),
    ParamSpec(
        "render_floor",
        "painted",
        "how the floor is drawn, same image: painted (no floor geometry, its pixels painted per view, fastest), "
        "tiled (20x20 quads), box (PyBullet's GEOM_BOX)",
        choices=FLOOR_MODES,
    ),
    ParamSpec(
        "realistic",
        False,
        "camera realism preset: every camera imperfection below that is not given at "
        f"start is switched on with its realistic value: exposure_time {REALISTIC['exposure_time']:.4g} s, "
        f"image_noise_std {REALISTIC['image_noise_std']:g}, shot_noise {REALISTIC['shot_noise']:g}, "
        f"distortion_coeffs {list(REALISTIC['distortion_coeffs'])}, right_camera_gain "
        f"{list(REALISTIC['right_camera_gain'])}, brightness_amplitude {REALISTIC['brightness_amplitude']:g}",
    ),
    ParamSpec(
        "exposure_time",
        0.0,
        "shutter time before each frame's stamp [s]: motion blur integrated over the "
        "simulated motion of the head and the marker (0 = instantaneous; realistic: 1/60 s, an NTSC CCD "
        "camcorder's field)",
        0.0,
        1.0,
    ),
    ParamSpec(
        "blur_step_px",
        4.0,
        "motion blur: at most this image distance between two of the renders "
        "averaged over the exposure, each smeared over its own part [px] (their number grows with the "
        "motion)",
        0.05,
        100.0,
    ),
    ParamSpec(
        "blur_max_subframes",
        16,
        "motion blur: at most this many renders per exposure (cost: one render each; a still scene costs one)",
        1,
        256,
    ),
    ParamSpec(
        "distortion_model", "plumb_bob", "lens distortion model, published in CameraInfo", choices=DISTORTION_MODELS
    ),
    ParamSpec(
        "distortion_coeffs",
        list(NO_DISTORTION),
        "lens distortion D = [k1, k2, p1, p2, k3] of both "
        "cameras (plumb_bob, as CameraInfo.d; all 0 = none; realistic: k1 -0.05, barrel)",
        -10.0,
        10.0,
        lengths=(5,),
    ),
    ParamSpec("image_noise_std", 0.0, "read noise: Gaussian, std dev in grey levels (0 = off)", 0.0, 100.0),
    ParamSpec(
        "shot_noise",
        0.0,
        "shot (photon) noise: variance = shot_noise x signal [grey levels^2 per grey level] (0 = off)",
        0.0,
        100.0,
    ),
    ParamSpec(
        "right_camera_gain",
        [1.0, 1.0, 1.0],
        "RGB gains of the right camera relative to the left (two "
        "units of one camcorder model differ in gain and white balance)",
        0.2,
        5.0,
        lengths=(3,),
    ),
    ParamSpec(
        "brightness_amplitude",
        0.0,
        "exposure change: images scaled by 1 + a sin(2 pi t / brightness_period) (0 = off)",
        0.0,
        0.99,
    ),
    ParamSpec("brightness_period", 10.0, "period of the exposure change [s]", 0.01, 1e6),
    ParamSpec("realism_seed", 0, "seed of the image noise (deterministic per frame)", 0, 2**31),
    ParamSpec(
        "hide_interval",
        [],
        "[t0, t1]: the hide_target is not drawn from sim time t0 to t1 [s] (a lost "
        "target; its ground truth is still published); [] = never",
        0.0,
        1e7,
        lengths=(0, 2),
        increasing=True,
    ),
    ParamSpec("hide_target", "marker", "what hide_interval hides: the whole marker or one ball", choices=HIDE_TARGETS),
    # --- the rig (vs_sim.rig): what the real rig adds, seen only in the images and the joint states -------
    ParamSpec(
        "rig",
        "ideal",
        "ideal: the nominal rig; paper: every rig_* parameter not given at start takes its RIG_PAPER value "
        "(vs_sim/README.md gives each value's source)",
        choices=RIG_MODELS,
    ),
    ParamSpec(
        "rig_stereo_error",
        [0.0] * 6,
        "stereo calibration error: the right camera's true pose off its calibrated one in Σ_C, [x, y, z] m "
        "and a rotation vector [rad]; the renderer uses it, CameraInfo does not",
        -1.0,
        1.0,
        lengths=(6,),
    ),
    ParamSpec(
        "rig_focal_error",
        0.0,
        "relative error of both lenses' true focal length against the calibrated one (renderer only)",
        -0.5,
        0.5,
    ),
    ParamSpec(
        "rig_hand_eye_offset",
        [0.0] * 6,
        "hand-eye calibration error: the true camera head in the URDF's Σ_C, [x, y, z] m and a rotation "
        "vector [rad] (renderer only)",
        -1.0,
        1.0,
        lengths=(6,),
    ),
    ParamSpec(
        "rig_mount_frequency",
        0.0,
        "compliant camera mount: natural frequency of the head turning on it [Hz], driven by the hand's own "
        "accelerations (0 = rigid)",
        0.0,
        300.0,
    ),
    ParamSpec("rig_mount_damping", 0.05, "compliant camera mount: damping ratio", 0.0, 10.0),
    ParamSpec(
        "rig_mount_lever",
        [0.0, 0.0, 0.05],
        "compliant camera mount: the head's centre of mass from the mount point, in Σ_C [m]",
        -1.0,
        1.0,
        lengths=(3,),
    ),
    ParamSpec(
        "rig_interlace",
        False,
        "interlaced fields: the odd image rows are exposed 1/60 s before the even rows (two renders a frame)",
    ),
    ParamSpec(
        "rig_latency_jitter",
        0.0,
        "lockstep: each command applies up to this much later than command_latency, uniformly, deterministic "
        "per frame and realism_seed [s]",
        0.0,
        1.0,
    ),
    ParamSpec(
        "rig_encoder_resolution",
        0.0,
        "the published joint angles are multiples of this [rad per count] (0 = exact)",
        0.0,
        0.1,
    ),
    # --- the marker ------------------------------------------------------------------------------------
    ParamSpec(
        "marker_source",
        "param",
        "param: a still marker at w_T_m / c_psi_m_at_start; topic: placed "
        "before each render from /mobile_target/w_T_m (lockstep: the pose stamped like the frame)",
        choices=("param", "topic"),
    ),
    ParamSpec(
        "w_T_m",
        [],
        "marker pose in the world [x, y, z, qx, qy, qz, qw] (m, unit quaternion); empty = use c_psi_m_at_start",
        -100.0,
        100.0,
        lengths=(0, 7),
    ),
    ParamSpec(
        "c_psi_m_at_start",
        list(E1_START_C_PSI_M),
        "marker placed so that the start hand pose sees it "
        "at c_psi_m = [x, y, z, eps1, eps2, eps3] (default: E1's start)",
        -100.0,
        100.0,
        lengths=(6,),
    ),
    # --- the arm ---------------------------------------------------------------------------------------
    ParamSpec(
        "q_start",
        Q_E0.tolist(),
        "start joint configuration S1..W2 [rad] (default: w_T_E0, Eq. 15)",
        -10.0,
        10.0,
        lengths=(7,),
    ),
    ParamSpec(
        "velocity_limits",
        None,
        "joint velocity limits S1..W2 [rad/s], default the URDF's velocity limits; commands are clamped to them",
        1e-3,
        100.0,
        lengths=(7,),
        kind="float_array",
    ),
    ParamSpec(
        "kp_scale",
        DEFAULT_KP_SCALE,
        "servo amplifier: K_SP = kp_scale * Table-1 K_SP * rotor inertia [1/s per table unit]",
        1e-6,
        10.0,
    ),
    ParamSpec(
        "ki_scale", DEFAULT_KI_SCALE, "servo amplifier: K_SI = ki_scale * Table-1 K_SI * rotor inertia", 0.0, 1000.0
    ),
    ParamSpec("limit_margin", 0.02, "joints stop this far inside their URDF position limits [rad]", 0.0, 0.5),
    ParamSpec("limit_gain", 5.0, "near a limit q_dot_d is braked to limit_gain * distance [1/s]", 0.0, 1000.0),
    ParamSpec("gravity", True, "gravity on (the amplifier starts holding the arm against it)"),
    # --- visualisation ---------------------------------------------------------------------------------
    ParamSpec(
        "tf",
        True,
        "publish /tf (every PA-10 link and marker_true at each camera frame), "
        "/tf_static and /robot_description (the URDF), as robot_state_publisher would",
    ),
)
SPEC_BY_NAME = {s.name: s for s in SPECS}
DEFAULTS = {s.name: s.default for s in SPECS}
