"""Message <-> numpy/Pinocchio conversions used by every node.

Every function validates its input and raises ``ValueError`` with a message that names the offending
field (``Image.encoding``, ``Pose.orientation``, ``JointState.velocity`` ...), so a node can log one
clear line and drop the message instead of acting on garbage.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence

import numpy as np
import pinocchio as pin
from builtin_interfaces.msg import Time
from geometry_msgs.msg import Pose, PoseStamped, TransformStamped
from sensor_msgs.msg import CameraInfo, Image, JointState
from std_msgs.msg import String
from tf2_msgs.msg import TFMessage

from . import se3
from .camera import Pinhole, StereoRig, check_distortion
from .contract import JOINT_NAMES

# --- time ---------------------------------------------------------------------------------------------


def stamp_to_ns(stamp: Time) -> int:
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


def ns_to_stamp(ns: int) -> Time:
    ns = int(ns)
    if ns < 0:
        raise ValueError(f"stamp must not be negative, got {ns} ns")
    return Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


def stamp_to_sec(stamp: Time) -> float:
    return stamp_to_ns(stamp) * 1e-9


# --- poses --------------------------------------------------------------------------------------------


def se3_to_pose(T) -> Pose:
    T = se3.as_se3(T)
    p, q = se3.se3_to_quat_xyzw(T)
    if not (np.all(np.isfinite(p)) and np.all(np.isfinite(q))):
        raise ValueError("SE3 is not finite")
    msg = Pose()
    msg.position.x, msg.position.y, msg.position.z = (float(v) for v in p)
    msg.orientation.x, msg.orientation.y, msg.orientation.z, msg.orientation.w = (float(v) for v in q)
    return msg


def pose_to_se3(msg: Pose, *, name: str = "Pose") -> pin.SE3:
    """Pose -> pin.SE3; non-finite values or a non-unit quaternion raise ``ValueError`` naming the field."""
    p = (msg.position.x, msg.position.y, msg.position.z)
    q = (msg.orientation.x, msg.orientation.y, msg.orientation.z, msg.orientation.w)
    return se3.quat_xyzw_to_se3(p, q, name=name)


def se3_to_pose_stamped(T, stamp: Time, frame_id: str) -> PoseStamped:
    msg = PoseStamped()
    msg.header.stamp = stamp
    msg.header.frame_id = frame_id
    msg.pose = se3_to_pose(T)
    return msg


def se3_to_pose_stamped_bytes(T, sec: int, nanosec: int, frame_id: str) -> bytes:
    """``se3_to_pose_stamped``'s serialized bytes, written directly (``vs_interfaces.cdr``)."""
    from . import cdr

    p, q = se3.se3_to_quat_xyzw(se3.as_se3(T))
    if not (np.all(np.isfinite(p)) and np.all(np.isfinite(q))):
        raise ValueError("SE3 is not finite")
    return cdr.pose_stamped(sec, nanosec, frame_id, p, q)


# --- TF ----------------------------------------------------------------------------------------------


def se3_to_transform_stamped(T, stamp: Time, parent: str, child: str) -> TransformStamped:
    """ᵖᵃʳᵉⁿᵗT_child as geometry_msgs/TransformStamped (header.frame_id = parent, child_frame_id = child)."""
    pose = se3_to_pose(T)
    msg = TransformStamped()
    msg.header.stamp = stamp
    msg.header.frame_id = parent
    msg.child_frame_id = child
    msg.transform.translation.x, msg.transform.translation.y, msg.transform.translation.z = (
        pose.position.x,
        pose.position.y,
        pose.position.z,
    )
    msg.transform.rotation = pose.orientation
    return msg


def transform_to_se3(msg: TransformStamped) -> pin.SE3:
    t, r = msg.transform.translation, msg.transform.rotation
    return se3.quat_xyzw_to_se3((t.x, t.y, t.z), (r.x, r.y, r.z, r.w), name=f"transform {msg.child_frame_id}")


def tf_message(transforms: Iterable, stamp: Time) -> TFMessage:
    """A tf2_msgs/TFMessage from ``vs_interfaces.tf_tree.Transform`` items, all stamped ``stamp``."""
    return TFMessage(transforms=[se3_to_transform_stamped(t.T, stamp, t.parent, t.child) for t in transforms])


def tf_message_bytes(transforms: Iterable, stamp: Time) -> bytes:
    """``tf_message``'s serialized bytes, written directly (``vs_interfaces.cdr``: what a publisher sends)."""
    from . import cdr

    rows = [(t.parent, t.child, np.concatenate(se3.se3_to_quat_xyzw(t.T))) for t in transforms]
    return cdr.tf_message(int(stamp.sec), int(stamp.nanosec), rows)


def string_msg(text: str) -> String:
    return String(data=text)


# --- images -------------------------------------------------------------------------------------------

_CHANNELS = {"rgb8": 3, "bgr8": 3}


def image_to_ndarray(msg: Image, *, encoding: str = "rgb8") -> np.ndarray:
    """Image -> (height, width, 3) uint8 array in ``encoding`` order (rgb8; bgr8 input is converted).

    Raises ``ValueError`` naming the field when the encoding is not supported, the sizes are not
    positive, ``step`` disagrees with ``width`` or the data length disagrees with ``step * height``.
    """
    if msg.encoding not in _CHANNELS:
        raise ValueError(f"Image.encoding {msg.encoding!r} is not supported; expected one of {sorted(_CHANNELS)}")
    if msg.width <= 0 or msg.height <= 0:
        raise ValueError(f"Image.width/height must be positive, got {msg.width}x{msg.height}")
    ch = _CHANNELS[msg.encoding]
    if msg.step < msg.width * ch:
        raise ValueError(f"Image.step {msg.step} is smaller than width*channels = {msg.width * ch}")
    expected = msg.step * msg.height
    data = msg.data
    n = len(data)
    if n != expected:
        raise ValueError(f"Image.data has {n} bytes, but step*height = {expected}")
    buf = np.frombuffer(
        bytes(data) if not isinstance(data, (bytes, bytearray, memoryview, np.ndarray)) else data, dtype=np.uint8
    )
    img = buf.reshape(msg.height, msg.step)[:, : msg.width * ch].reshape(msg.height, msg.width, ch)
    if msg.encoding != encoding:
        img = img[:, :, ::-1]  # rgb8 <-> bgr8 swap the channel order
    return np.ascontiguousarray(img)


def ndarray_to_image(img: np.ndarray, stamp: Time, frame_id: str, *, encoding: str = "rgb8") -> Image:
    a = np.asarray(img)
    if a.dtype != np.uint8 or a.ndim != 3 or a.shape[2] != 3:
        raise ValueError(f"expected an (H, W, 3) uint8 array, got {a.dtype} {a.shape}")
    if encoding not in _CHANNELS:
        raise ValueError(f"encoding {encoding!r} is not supported")
    msg = Image()
    msg.header.stamp = stamp
    msg.header.frame_id = frame_id
    msg.height, msg.width = int(a.shape[0]), int(a.shape[1])
    msg.encoding = encoding
    msg.is_bigendian = 0
    msg.step = int(a.shape[1] * 3)
    msg.data = np.ascontiguousarray(a).tobytes()
    return msg


# --- camera info --------------------------------------------------------------------------------------


def stereo_camera_infos(
    rig: StereoRig, stamp: Time, frame_left: str, frame_right: str
) -> tuple[CameraInfo, CameraInfo]:
    """CameraInfo pair for an ideal rectified stereo rig (right P carries -fx*baseline, as ROS stereo)."""
    P_l, P_r = rig.projection_matrices()
    out = []
    for P, frame in ((P_l, frame_left), (P_r, frame_right)):
        m = CameraInfo()
        m.header.stamp = stamp
        m.header.frame_id = frame
        m.width, m.height = rig.camera.width, rig.camera.height
        m.distortion_model = rig.camera.distortion_model
        m.d = [float(v) for v in rig.camera.D]
        m.k = [float(v) for v in rig.camera.K.ravel()]
        m.r = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]
        m.p = [float(v) for v in P.ravel()]
        out.append(m)
    return out[0], out[1]


def camera_infos_to_rig(left: CameraInfo, right: CameraInfo) -> StereoRig:
    """CameraInfo pair -> StereoRig; raises ``ValueError`` naming the field when they are inconsistent."""
    for side, m in (("left", left), ("right", right)):
        if m.width <= 0 or m.height <= 0:
            raise ValueError(f"{side} CameraInfo.width/height must be positive, got {m.width}x{m.height}")
        if len(m.p) != 12 or not np.all(np.isfinite(np.asarray(m.p, float))):
            raise ValueError(f"{side} CameraInfo.p must be 12 finite numbers")
    if (left.width, left.height) != (right.width, right.height):
        raise ValueError(
            f"left/right CameraInfo sizes differ: {left.width}x{left.height} vs {right.width}x{right.height}"
        )
    P = np.asarray(left.p, float).reshape(3, 4)
    Pr = np.asarray(right.p, float).reshape(3, 4)
    fx, fy, cx, cy = P[0, 0], P[1, 1], P[0, 2], P[1, 2]
    if fx <= 0 or fy <= 0:
        raise ValueError(f"CameraInfo.p focal lengths must be positive, got fx={fx}, fy={fy}")
    baseline = -Pr[0, 3] / Pr[0, 0]
    for side, m in (("left", left), ("right", right)):
        try:
            check_distortion(m.distortion_model or "plumb_bob", list(m.d), f"{side} CameraInfo.distortion_model/d:")
        except ValueError as exc:
            raise ValueError(str(exc)) from None
    if list(left.d) != list(right.d) or left.distortion_model != right.distortion_model:
        raise ValueError(
            f"left/right CameraInfo distortion differ: {left.distortion_model} {list(left.d)} vs "
            f"{right.distortion_model} {list(right.d)} (the rig model has one lens for both)"
        )
    cam = Pinhole(
        int(left.width),
        int(left.height),
        float(fx),
        float(fy),
        float(cx),
        float(cy),
        check_distortion(left.distortion_model or "plumb_bob", list(left.d)),
    )
    return StereoRig(cam, float(baseline))


# --- joint states -------------------------------------------------------------------------------------


def joint_state_to_arrays(
    msg: JointState,
    *,
    names: Sequence[str] = JOINT_NAMES,
    fields: Iterable[str] = ("position", "velocity"),
) -> dict[str, np.ndarray]:
    """JointState -> {field: array in the order of ``names``} for the requested fields.

    ``msg.name`` may list the joints in any order but must contain every name in ``names``; each requested
    field must have one finite value per name in ``msg.name``. Otherwise ``ValueError`` names the field.
    """
    msg_names = list(msg.name)
    if len(set(msg_names)) != len(msg_names):
        raise ValueError(f"JointState.name has duplicates: {msg_names}")
    missing = [n for n in names if n not in msg_names]
    if missing:
        raise ValueError(f"JointState.name lacks joints {missing} (got {msg_names})")
    idx = [msg_names.index(n) for n in names]
    out: dict[str, np.ndarray] = {}
    for f in fields:
        values = np.asarray(getattr(msg, f), dtype=float)
        if values.shape != (len(msg_names),):
            raise ValueError(f"JointState.{f} has {values.size} values for {len(msg_names)} names")
        v = values[idx]
        if not np.all(np.isfinite(v)):
            raise ValueError(f"JointState.{f} is not finite: {v.tolist()}")
        out[f] = v
    return out


def arrays_to_joint_state(
    stamp: Time,
    *,
    names: Sequence[str] = JOINT_NAMES,
    position=None,
    velocity=None,
    effort=None,
    frame_id: str = "",
) -> JointState:
    msg = JointState()
    msg.header.stamp = stamp
    msg.header.frame_id = frame_id
    msg.name = list(names)
    for f, v in (("position", position), ("velocity", velocity), ("effort", effort)):
        if v is not None:
            a = np.asarray(v, dtype=float).ravel()
            if a.size != len(names):
                raise ValueError(f"JointState.{f}: {a.size} values for {len(names)} names")
            setattr(msg, f, a.tolist())
    return msg
