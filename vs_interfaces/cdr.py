"""The CDR bytes of the suite's busiest messages, written from numpy arrays and read as numpy views (no rclpy).

rclpy converts a message to C field by field, in Python's C API, on every publish: a MarkerArray of 100 points,
a /tf of a dozen transforms, a 320x240 image each cost more than sending them. What the nodes publish once per
frame is written here straight into its serialized form (``rclpy.serialization.serialize_message``'s bytes, which
a publisher sends as they are: ``publisher.publish(data)``); an image subscribed raw is read as a view of the
bytes it came in (``image_view``). The encoding is ROS 2's CDR (XCDR1, little endian): a 4-byte encapsulation
header, then each field aligned to its own size (counted from the end of the header); strings as uint32 length
(with the terminating NUL) and bytes; sequences as uint32 count and elements. tests/unit/test_interfaces_cdr.py
holds every writer to ``serialize_message`` of the same message, byte for byte.
"""

from __future__ import annotations

import struct
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

HEADER = b"\x00\x01\x00\x00"  #: CDR_LE encapsulation
_U32 = struct.Struct("<I")
_I32x2 = struct.Struct("<iI")


class Writer:
    """CDR fields appended to one buffer, each aligned to its own size."""

    __slots__ = ("buf",)

    def __init__(self) -> None:
        self.buf = bytearray(HEADER)

    def _align(self, n: int) -> None:
        pad = -(len(self.buf) - 4) % n
        if pad:
            self.buf += b"\x00" * pad

    def u8(self, v: int) -> None:
        self.buf.append(v & 0xFF)

    def bool(self, v: bool) -> None:
        self.buf.append(1 if v else 0)

    def u32(self, v: int) -> None:
        self._align(4)
        self.buf += _U32.pack(v)

    def i32(self, v: int) -> None:
        self._align(4)
        self.buf += struct.pack("<i", v)

    def f32s(self, values) -> None:
        """Consecutive float32 fields (a ColorRGBA, ...)."""
        self._align(4)
        self.buf += np.asarray(values, dtype="<f4").tobytes()

    def f64s(self, values) -> None:
        """Consecutive float64 fields (a Point, a Pose, a fixed-size float64 array, ...)."""
        self._align(8)
        self.buf += np.asarray(values, dtype="<f8").tobytes()

    def string(self, s: str) -> None:
        b = s.encode()
        self._align(4)
        self.buf += _U32.pack(len(b) + 1) + b + b"\x00"

    def strings(self, items: Sequence[str]) -> None:
        self.u32(len(items))
        for s in items:
            self.string(s)

    def f64_seq(self, values) -> None:
        a = np.asarray(values, dtype="<f8").ravel()
        self.u32(a.size)
        if a.size:
            self._align(8)
            self.buf += a.tobytes()

    def bytes_seq(self, data) -> None:
        """A uint8[] (an image's data): count, then the bytes."""
        mv = memoryview(data).cast("B")
        self.u32(mv.nbytes)
        self.buf += mv

    def stamp(self, sec: int, nanosec: int) -> None:
        self._align(4)
        self.buf += _I32x2.pack(sec, nanosec)

    def header(self, sec: int, nanosec: int, frame_id: str) -> None:
        self.stamp(sec, nanosec)
        self.string(frame_id)

    def bytes(self) -> bytes:
        return bytes(self.buf)


def image(sec: int, nanosec: int, frame_id: str, pixels: np.ndarray, encoding: str = "rgb8") -> bytes:
    """sensor_msgs/Image of an (H, W, 3) uint8 array (``conversions.ndarray_to_image``'s message)."""
    if pixels.dtype != np.uint8 or pixels.ndim != 3:
        raise ValueError(f"an image must be an (H, W, C) uint8 array, got {pixels.dtype} {pixels.shape}")
    h, w, c = pixels.shape
    out = Writer()
    out.header(sec, nanosec, frame_id)
    out.u32(h)
    out.u32(w)
    out.string(encoding)
    out.u8(0)  # is_bigendian
    out.u32(w * c)  # step
    out.u32(h * w * c)  # data: count, then the bytes (one copy, into the message)
    return b"".join((out.buf, memoryview(np.ascontiguousarray(pixels)).cast("B")))


@dataclass(frozen=True)
class Stamp:
    sec: int
    nanosec: int


@dataclass(frozen=True)
class Header:
    stamp: Stamp
    frame_id: str


@dataclass(frozen=True)
class ImageView:
    """A serialized sensor_msgs/Image, read: the message's fields under their names (what code reading an Image
    message reads), ``data`` a read-only uint8 view into the bytes it came in (no copy)."""

    header: Header
    height: int
    width: int
    encoding: str
    is_bigendian: int
    step: int
    data: np.ndarray


def image_view(data: bytes) -> ImageView:
    """The fields of a serialized sensor_msgs/Image; ``ValueError`` for bytes that are not one."""
    try:
        r = Reader(data)
        sec, nanosec = r.stamp()
        frame_id = r.string()
        height, width = r.u32(), r.u32()
        encoding = r.string()
        bigendian = r.u8()
        step = r.u32()
        n = r.u32()
        if r.pos + n > len(data):
            raise ValueError(f"{n} bytes of data announced, {len(data) - r.pos} there")
        pixels = np.frombuffer(data, dtype=np.uint8, count=n, offset=r.pos)
    except (struct.error, IndexError, ValueError, UnicodeDecodeError) as exc:
        raise ValueError(f"not a serialized sensor_msgs/Image: {exc}") from None
    return ImageView(Header(Stamp(sec, nanosec), frame_id), height, width, encoding, bigendian, step, pixels)


class Reader:
    """CDR fields read in order from serialized bytes."""

    __slots__ = ("data", "pos")

    def __init__(self, data: bytes):
        if data[:2] not in (b"\x00\x01", b"\x00\x00") or len(data) < 4:
            raise ValueError("no CDR encapsulation header")
        if data[:2] != b"\x00\x01":
            raise ValueError("big-endian CDR is not read here")
        self.data, self.pos = data, 4

    def _align(self, n: int) -> None:
        self.pos += -(self.pos - 4) % n

    def u8(self) -> int:
        v = self.data[self.pos]
        self.pos += 1
        return v

    def u32(self) -> int:
        self._align(4)
        (v,) = _U32.unpack_from(self.data, self.pos)
        self.pos += 4
        return int(v)

    def stamp(self) -> tuple[int, int]:
        self._align(4)
        sec, nanosec = _I32x2.unpack_from(self.data, self.pos)
        self.pos += 8
        return int(sec), int(nanosec)

    def string(self) -> str:
        n = self.u32()
        if n < 1 or self.pos + n > len(self.data):
            raise ValueError(f"string of length {n} at byte {self.pos} of {len(self.data)}")
        s = bytes(self.data[self.pos : self.pos + n - 1]).decode()
        self.pos += n
        return s


def pose_stamped(sec: int, nanosec: int, frame_id: str, xyz, qxyzw) -> bytes:
    """geometry_msgs/PoseStamped (position, orientation x y z w)."""
    out = Writer()
    out.header(sec, nanosec, frame_id)
    out.f64s(np.concatenate((np.asarray(xyz, float), np.asarray(qxyzw, float))))
    return out.bytes()


def joint_state(
    sec: int, nanosec: int, names: Sequence[str], position=(), velocity=(), effort=(), frame_id: str = ""
) -> bytes:
    """sensor_msgs/JointState."""
    out = Writer()
    out.header(sec, nanosec, frame_id)
    out.strings(names)
    out.f64_seq(position)
    out.f64_seq(velocity)
    out.f64_seq(effort)
    return out.bytes()


def clock(sec: int, nanosec: int) -> bytes:
    """rosgraph_msgs/Clock."""
    out = Writer()
    out.stamp(sec, nanosec)
    return out.bytes()


def tf_message(sec: int, nanosec: int, transforms: Sequence[tuple[str, str, np.ndarray]]) -> bytes:
    """tf2_msgs/TFMessage of (parent, child, [x y z qx qy qz qw]) transforms, all stamped alike."""
    out = Writer()
    out.u32(len(transforms))
    for parent, child, xyzq in transforms:
        out.header(sec, nanosec, parent)
        out.string(child)
        out.f64s(xyzq)
    return out.bytes()


#: visualization_msgs/Marker's fields after ``colors`` that the suite leaves empty: texture_resource "",
#: texture (sensor_msgs/CompressedImage: header, format "", data []), uv_coordinates [], text "", mesh_resource "",
#: mesh_file (MeshFile: filename "", data []), mesh_use_embedded_materials false
def _marker_tail(out: Writer) -> None:
    out.string("")  # texture_resource
    out.header(0, 0, "")  # texture.header
    out.string("")  # texture.format
    out.u32(0)  # texture.data
    out.u32(0)  # uv_coordinates
    out.string("")  # text
    out.string("")  # mesh_resource
    out.string("")  # mesh_file.filename
    out.u32(0)  # mesh_file.data
    out.bool(False)  # mesh_use_embedded_materials


def marker(
    out: Writer,
    sec: int,
    nanosec: int,
    frame_id: str,
    ns: str,
    marker_id: int,
    kind: int,
    action: int,
    *,
    scale: float = 0.0,
    rgba=(0.0, 0.0, 0.0, 0.0),
    points: np.ndarray | None = None,
    colours: np.ndarray | None = None,
    frame_locked: bool = False,
) -> None:
    """One visualization_msgs/Marker into ``out``: pose identity, scale (s, s, s), colour, lifetime 0, the points
    ((n, 3)) and their colours ((n, 4) or none)."""
    out.header(sec, nanosec, frame_id)
    out.string(ns)
    out.i32(marker_id)
    out.i32(kind)
    out.i32(action)
    out.f64s((0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0))  # pose: position, orientation (identity)
    out.f64s((scale, scale, scale))
    out.f32s(rgba)
    out.stamp(0, 0)  # lifetime
    out.bool(frame_locked)
    pts = np.zeros((0, 3)) if points is None else np.asarray(points, dtype=float).reshape(-1, 3)
    out.u32(len(pts))
    if len(pts):
        out.f64s(pts)
    cols = np.zeros((0, 4)) if colours is None else np.asarray(colours, dtype=float).reshape(-1, 4)
    out.u32(len(cols))
    if len(cols):
        out.f32s(cols)
    _marker_tail(out)


def servo_status(
    sec: int,
    nanosec: int,
    frame_id: str,
    state: int,
    message: str,
    position_error,
    orientation_error,
    joint_names: Sequence[str],
    q_dot_d,
    condition_number: float,
    velocity_scale: float,
) -> bytes:
    """vs_interfaces/ServoStatus."""
    out = Writer()
    out.header(sec, nanosec, frame_id)
    out.u8(state)
    out.string(message)
    out.f64s(np.concatenate((np.asarray(position_error, float), np.asarray(orientation_error, float))))
    out.strings(joint_names)
    out.f64_seq(q_dot_d)
    out.f64s((condition_number, velocity_scale))
    return out.bytes()


def pose_estimate(
    sec: int,
    nanosec: int,
    frame_id: str,
    xyz,
    qxyzw,
    *,
    fitness: float,
    generation: int,
    valid: bool,
    mff_applied: bool,
    processing_time: float,
    dropped_frames: int,
    estimator: str,
    target_twist_valid: bool,
    target_twist,
    target_twist_covariance,
    mff_target_applied: bool,
) -> bytes:
    """vs_interfaces/PoseEstimate (``target_twist``: [vx vy vz wx wy wz]; its covariance 36 values)."""
    out = Writer()
    out.header(sec, nanosec, frame_id)
    out.f64s(np.concatenate((np.asarray(xyz, float), np.asarray(qxyzw, float))))
    out.f64s((fitness,))
    out.u32(generation)
    out.bool(valid)
    out.bool(mff_applied)
    out.f64s((processing_time,))
    out.u32(dropped_frames)
    out.string(estimator)
    out.bool(target_twist_valid)
    out.f64s(target_twist)
    out.f64s(np.asarray(target_twist_covariance, float).reshape(36))
    out.bool(mff_target_applied)
    return out.bytes()
