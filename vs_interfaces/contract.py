"""The suite's contract: topic names, frame ids, joint names, QoS profiles and shared physical constants.

Every node takes its names from here; no node spells a topic name of its own. Nothing in this module
imports rclpy, so pure cores may import it too (QoS profiles are built lazily by ``qos()``).

Frames (read right to left in code, as in the paper: ``c_T_m`` is the marker in the camera frame):

=====================  ==================================================================================
``world``  (Σ_W)       arm base, z up
``e0``     (Σ_E0)      the hand's initial frame (Eq. 15), fixed in Σ_W
``camera`` (Σ_C)       hand = camera frame (the paper's Σ_C), midpoint of the stereo baseline, optical
                       convention: z along the optical axis, x to the right of the image, y down
``camera_left_optical`` / ``camera_right_optical``   the two cameras, at ∓ baseline/2 along x_C
``marker`` (Σ_M)       the 3-D marker's joining centre, see ``MARKER_BALLS``
``mobile_base`` (Σ_R)  the two-wheeled robot that may carry the marker; ``odom`` its odometry frame
=====================  ==================================================================================
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

# --- the arm -------------------------------------------------------------------------------------------
#: PA-10 joint names in kinematic order (roll, pitch, roll, pitch, roll, pitch, roll).
JOINT_NAMES: tuple[str, ...] = ("S1", "S2", "S3", "E1", "E2", "W1", "W2")
N_JOINTS = len(JOINT_NAMES)

# --- frames --------------------------------------------------------------------------------------------
FRAME_WORLD = "world"
FRAME_E0 = "e0"
FRAME_CAMERA = "camera"  # Σ_C: the hand; URDF link of the same name
FRAME_CAMERA_LEFT = "camera_left_optical"
FRAME_CAMERA_RIGHT = "camera_right_optical"
FRAME_MARKER = "marker"
FRAME_MOBILE_BASE = "mobile_base"
FRAME_ODOM = "odom"
FRAME_MARKER_TRUE = "marker_true"  # the true marker on /tf (vs-sim; evaluation only, like /ground_truth/*)
FRAME_MARKER_ESTIMATE = "marker_estimate"  # ᶜT̂_M on /tf (vs-recognition), child of camera

# --- the 3-D marker (Sec. 4.1): three balls of 50 mm diameter, 150 mm from the joining centre ----------
#: Ball centres in Σ_M [m]. Layout chosen by the suite (the paper does not give it): an orthogonal tripod,
#: red on +x_M, green on +y_M, blue on -z_M (towards a camera that looks along +z_M). Three distinct colours
#: on three non-collinear points make the pose unambiguous, and the blue arm along the line of sight turns
#: tilts about x_M / y_M into image displacements instead of small depth differences.
MARKER_BALL_RADIUS = 0.025
MARKER_ARM_LENGTH = 0.150
#: the thin rods that join each ball to the centre (from the centre to the ball's surface) [m]
MARKER_ROD_RADIUS = 0.004
MARKER_BALLS: dict[str, np.ndarray] = {
    "red": np.array([MARKER_ARM_LENGTH, 0.0, 0.0]),
    "green": np.array([0.0, MARKER_ARM_LENGTH, 0.0]),
    "blue": np.array([0.0, 0.0, -MARKER_ARM_LENGTH]),
}
#: Nominal RGB colours of the balls (0..255), used by the renderer and as the recogniser's colour model.
MARKER_COLOURS: dict[str, tuple[int, int, int]] = {
    "red": (220, 30, 30),
    "green": (30, 200, 40),
    "blue": (30, 50, 220),
}

# --- the stereo camera pair on the hand (Sec. 4.1) -----------------------------------------------------
CAMERA_HFOV_DEG = 38.0  # Sony CCD-TRV86, f = 3.6 mm on a 1/6-inch CCD
CAMERA_WIDTH = 320  # default image size (the paper does not give it)
CAMERA_HEIGHT = 240
CAMERA_FPS = 30.0
STEREO_BASELINE = 0.15  # [m] between the two optical centres (not in the paper; a parameter of vs_sim)

# --- the paper's fixed poses ---------------------------------------------------------------------------
#: Eq. (15): the hand's initial pose ʷT_E0 (optical axis along +x_W, 918 mm ahead, 455 mm up).
W_T_E0 = np.array(
    [
        [0.0, 0.0, 1.0, 0.918],
        [-1.0, 0.0, 0.0, 0.0],
        [0.0, -1.0, 0.0, 0.455],
        [0.0, 0.0, 0.0, 1.0],
    ]
)
#: ʷT_E0 (Eq. 15) as joint angles [rad], S1..W2, solved once with
#: ``kinematics.ArmKinematics().solve_ik(W_T_E0, kinematics.Q_E0_GUESS)`` (damped least squares on the SE(3) log
#: error, null-space pull towards the guess, then polished to a residual < 1e-12). The solution is the elbow-up
#: posture with the whole arm in the x-z plane of Σ_W: S1 = S3 = E2 = 0, S2 = 43.10°, E1 = 70.30°,
#: W1 = -23.39° (S2 + E1 + W1 = 90°: the flange normal, hence the optical axis, is horizontal along +x_W)
#: and W2 = -90° (x_C = -y_W, y_C = -z_W). Every joint is at most 51 % of its range (E1: 70.3° of ±137°),
#: and the singular values of ʷJ_C there are 2.01 ... 0.18 (no singularity near).
Q_E0 = np.array(
    [
        0.0,
        0.7521925028244538,
        0.0,
        1.2269102858070582,
        0.0,
        -0.4083064618366154,
        -1.5707963267948966,
    ]
)
#: Eq. (20): the marker on the mobile robot, ᴿT_M (300 mm ahead along x_R, 455 mm up, z_M along x_R).
R_T_M = np.array(
    [
        [0.0, 0.0, 1.0, 0.300],
        [-1.0, 0.0, 0.0, 0.0],
        [0.0, -1.0, 0.0, 0.455],
        [0.0, 0.0, 0.0, 1.0],
    ]
)


# --- topics --------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Topics:
    """All topic names of the suite (absolute; remap them with ``--ros-args -r old:=new``)."""

    clock: str = "/clock"  # rosgraph_msgs/Clock, published by vs_sim
    joint_states: str = "/joint_states"  # sensor_msgs/JointState at a fixed rate (>= 100 Hz)
    #: sensor_msgs/JointState stamped exactly at each camera frame (the q, q̇ that MFF needs, Eq. 3)
    frame_joint_states: str = "/stereo/joint_states"
    #: sensor_msgs/JointState with only ``velocity`` = q̇_d; header.stamp = the camera frame it answers
    joint_command: str = "/arm/joint_velocity_command"
    left_image: str = "/stereo/left/image_raw"  # sensor_msgs/Image rgb8
    left_info: str = "/stereo/left/camera_info"  # sensor_msgs/CameraInfo
    right_image: str = "/stereo/right/image_raw"
    right_info: str = "/stereo/right/camera_info"
    pose_estimate: str = "/recognition/pose_estimate"  # vs_interfaces/PoseEstimate (ᶜT_M)
    recognition_debug: str = "/recognition/debug_image"  # sensor_msgs/Image, projected model drawn in
    recognition_debug_right: str = "/recognition/debug_image_right"  # the same for the right camera
    recognition_markers: str = "/recognition/markers"  # visualization_msgs/MarkerArray (model, population, MFF)
    camera_frustums: str = "/stereo/frustums"  # visualization_msgs/MarkerArray, latched: both viewing pyramids
    servo_goal: str = "/servo/goal"  # geometry_msgs/PoseStamped ᶜᵈT_M (optional goal source)
    servo_status: str = "/servo/status"  # vs_interfaces/ServoStatus
    #: geometry_msgs/PoseStamped: the goal ᶜᵈT_M(t) the servo used for the frame it answers (for analysis)
    servo_active_goal: str = "/servo/active_goal"
    # ground truth: for evaluation and tests only, never for recognition or control
    gt_w_T_c: str = "/ground_truth/w_T_c"  # geometry_msgs/PoseStamped, true hand pose
    gt_w_T_m: str = "/ground_truth/w_T_m"  # true marker pose as rendered by vs_sim
    gt_c_T_m: str = "/ground_truth/c_T_m"  # true marker pose in the camera frame
    # the mobile robot
    mobile_odom: str = "/mobile_target/odom"  # nav_msgs/Odometry from wheel odometry
    mobile_joint_states: str = "/mobile_target/wheel_joint_states"  # sensor_msgs/JointState
    gt_w_T_r: str = "/ground_truth/w_T_r"  # geometry_msgs/PoseStamped, true robot pose
    #: geometry_msgs/PoseStamped, the marker pose the robot carries (vs_sim places the marker with it)
    mobile_w_T_m: str = "/mobile_target/w_T_m"
    # TF and robot models (for RViz / Foxglove)
    tf: str = "/tf"  # tf2_msgs/TFMessage: moving links, marker_true, marker_estimate, odom -> mobile_base
    tf_static: str = "/tf_static"  # tf2_msgs/TFMessage, latched: fixed joints, world -> base_link, world -> odom
    robot_description: str = "/robot_description"  # std_msgs/String, latched: the PA-10 URDF vs-sim loads
    mobile_robot_description: str = "/mobile_target/robot_description"  # std_msgs/String, latched
    #: diagnostic_msgs/DiagnosticArray: every node's health (OK / WARN / ERROR and its counters), ~1 Hz wall clock
    diagnostics: str = "/diagnostics"


TOPICS = Topics()

#: The suite's own message types, by topic (what a recorder or analysis expects to find).
TOPIC_TYPES: dict[str, str] = {
    TOPICS.clock: "rosgraph_msgs/msg/Clock",
    TOPICS.joint_states: "sensor_msgs/msg/JointState",
    TOPICS.frame_joint_states: "sensor_msgs/msg/JointState",
    TOPICS.joint_command: "sensor_msgs/msg/JointState",
    TOPICS.left_image: "sensor_msgs/msg/Image",
    TOPICS.left_info: "sensor_msgs/msg/CameraInfo",
    TOPICS.right_image: "sensor_msgs/msg/Image",
    TOPICS.right_info: "sensor_msgs/msg/CameraInfo",
    TOPICS.pose_estimate: "vs_interfaces/msg/PoseEstimate",
    TOPICS.recognition_debug: "sensor_msgs/msg/Image",
    TOPICS.recognition_debug_right: "sensor_msgs/msg/Image",
    TOPICS.recognition_markers: "visualization_msgs/msg/MarkerArray",
    TOPICS.camera_frustums: "visualization_msgs/msg/MarkerArray",
    TOPICS.servo_goal: "geometry_msgs/msg/PoseStamped",
    TOPICS.servo_status: "vs_interfaces/msg/ServoStatus",
    TOPICS.servo_active_goal: "geometry_msgs/msg/PoseStamped",
    TOPICS.gt_w_T_c: "geometry_msgs/msg/PoseStamped",
    TOPICS.gt_w_T_m: "geometry_msgs/msg/PoseStamped",
    TOPICS.gt_c_T_m: "geometry_msgs/msg/PoseStamped",
    TOPICS.mobile_odom: "nav_msgs/msg/Odometry",
    TOPICS.mobile_joint_states: "sensor_msgs/msg/JointState",
    TOPICS.gt_w_T_r: "geometry_msgs/msg/PoseStamped",
    TOPICS.mobile_w_T_m: "geometry_msgs/msg/PoseStamped",
    TOPICS.tf: "tf2_msgs/msg/TFMessage",
    TOPICS.tf_static: "tf2_msgs/msg/TFMessage",
    TOPICS.robot_description: "std_msgs/msg/String",
    TOPICS.mobile_robot_description: "std_msgs/msg/String",
    TOPICS.diagnostics: "diagnostic_msgs/msg/DiagnosticArray",
}
#: Topics whose publishers are transient local (latched): a late subscriber gets the last message.
LATCHED_TOPICS = frozenset(
    {TOPICS.tf_static, TOPICS.robot_description, TOPICS.mobile_robot_description, TOPICS.camera_frustums}
)
IMAGE_TOPICS = frozenset(
    {TOPICS.left_image, TOPICS.right_image, TOPICS.recognition_debug, TOPICS.recognition_debug_right}
)


# --- QoS -----------------------------------------------------------------------------------------------
def qos(kind: str):
    """QoS profile by kind: ``"sensor"`` (images, camera infos; the subscribers of the frame-stamped joint
    states), ``"state"`` (joint states, the frame-stamped ones' publisher, poses, status, ground truth),
    ``"command"`` (q̇_d), ``"clock"``, ``"tf"`` (tf2's dynamic broadcaster: reliable, depth 100), ``"latched"``
    (/tf_static, /robot_description: reliable, transient local, depth 1, as tf2's static broadcaster and
    robot_state_publisher).

    Publishers are RELIABLE so that a lockstep run loses nothing (a best-effort subscriber still matches a
    reliable publisher); subscribers that prefer the newest sample may ask for ``"sensor_latest"``
    (best effort, depth 1).
    """
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

    table = {
        "sensor": (ReliabilityPolicy.RELIABLE, 4),
        "sensor_latest": (ReliabilityPolicy.BEST_EFFORT, 1),
        # deep enough that a reader busy for a second of sim time (e.g. a recorder starting up) loses nothing
        "state": (ReliabilityPolicy.RELIABLE, 200),
        "command": (ReliabilityPolicy.RELIABLE, 10),
        "clock": (ReliabilityPolicy.RELIABLE, 200),
        "tf": (ReliabilityPolicy.RELIABLE, 100),
        "latched": (ReliabilityPolicy.RELIABLE, 1),
    }
    try:
        reliability, depth = table[kind]
    except KeyError:
        raise ValueError(f"unknown QoS kind {kind!r}; expected one of {sorted(table)}") from None
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=depth,
        reliability=reliability,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if kind == "latched" else DurabilityPolicy.VOLATILE,
    )
