"""Plausibility checks on incoming messages that several nodes share, pure Python (no rclpy).

Each check raises ``ValueError`` with a message that names the field and the bound; the node turns it into
a ``BadInput`` rejection of its own kind (one throttled log line, counted) and drops the message. What a
*malformed* message is (non-finite, wrong length, unnormalised quaternion) is ``conversions``' business;
these are the checks of well-formed messages that cannot be true: a foreign frame id, a negative or
far-future stamp, a marker behind the camera or kilometres away, joint angles far beyond the arm's limits.

The bounds are deliberately loose (garbage detectors, not safety limits: those are vs_sim's and
vs_servo's own).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, Protocol

import numpy as np


class _Pose(Protocol):  # a pin.SE3 (anything with a translation)
    @property
    def translation(self) -> Any: ...


#: A marker pose (estimate or goal) farther than this from the camera is garbage [m].
MAX_MARKER_DISTANCE_CAMERA_M = 10.0
#: A marker pose farther than this from the world origin is garbage [m].
MAX_MARKER_DISTANCE_WORLD_M = 100.0
#: A stamp more than this ahead of the receiver's clock is garbage [ns].
FUTURE_STAMP_TOLERANCE_NS = 1_000_000_000
#: A measured joint angle beyond its URDF limit by more than this is garbage [rad].
JOINT_LIMIT_SLACK_RAD = 0.5
#: A measured joint speed above this many times its URDF velocity limit is garbage.
JOINT_VELOCITY_SLACK = 10.0
#: A /clock more than this ahead of the last accepted one is garbage [ns] (vs_mobile_target has its own
#: parameter ``max_clock_jump``, same default).
MAX_CLOCK_JUMP_NS = 300 * 1_000_000_000


def check_frame_id(frame_id: str, expected: str, what: str, *, meaning: str = "") -> None:
    """``frame_id`` must be ``expected`` or empty (unset: the contract's frame is assumed)."""
    if frame_id not in ("", expected):
        raise ValueError(
            f"{what}.header.frame_id is {frame_id!r}, expected {expected!r}" + (f" ({meaning})" if meaning else "")
        )


def check_stamp_not_negative(stamp_sec: int, what: str) -> None:
    if stamp_sec < 0:
        raise ValueError(f"{what}.header.stamp is negative ({stamp_sec} s)")


def check_nanosec(nanosec: int, field: str) -> None:
    """A builtin_interfaces/Time's nanosec must be in [0, 1e9)."""
    if not 0 <= nanosec < 1_000_000_000:
        raise ValueError(f"{field}.nanosec {nanosec} is not in [0, 1e9)")


def check_not_future(stamp_ns: int, now_ns: int, what: str, tolerance_ns: int = FUTURE_STAMP_TOLERANCE_NS) -> None:
    """A stamp more than ``tolerance_ns`` ahead of the clock ``now_ns`` (no check while ``now_ns`` is 0: the
    clock has not started)."""
    if now_ns > 0 and stamp_ns - now_ns > tolerance_ns:
        raise ValueError(
            f"{what} stamped {stamp_ns} ns is {(stamp_ns - now_ns) * 1e-9:.3f} s ahead of the clock ({now_ns} ns)"
        )


def check_marker_in_camera(c_T_m: _Pose, field: str, max_distance: float = MAX_MARKER_DISTANCE_CAMERA_M) -> None:
    """A ᶜT_M (or ᶜᵈT_M) the cameras could see: in front of the camera and not farther than ``max_distance``."""
    p = np.asarray(c_T_m.translation)
    if not p[2] > 0.0:
        raise ValueError(f"{field}.position.z = {p[2]:g} m: the marker would be behind the camera")
    if np.linalg.norm(p) > max_distance:
        raise ValueError(f"{field}.position is {np.linalg.norm(p):.3g} m from the camera (> {max_distance:g} m)")


def check_marker_in_world(
    w_T_m: _Pose, field: str = "marker pose", max_distance: float = MAX_MARKER_DISTANCE_WORLD_M
) -> None:
    d = float(np.linalg.norm(np.asarray(w_T_m.translation)))
    if d > max_distance:
        raise ValueError(f"{field} position is {d:.3g} m from the world origin (> {max_distance:g} m)")


def check_joint_state(
    q: np.ndarray,
    q_dot: np.ndarray | None,
    lower: np.ndarray,
    upper: np.ndarray,
    velocity_limits: np.ndarray,
    names: Sequence[str],
    *,
    limit_slack: float = JOINT_LIMIT_SLACK_RAD,
    velocity_slack: float = JOINT_VELOCITY_SLACK,
) -> None:
    """Measured q (and q̇, if given) an arm with these limits can have, with generous slack."""
    if q_dot is not None and np.any(np.abs(q_dot) > velocity_slack * np.asarray(velocity_limits)):
        raise ValueError(
            f"JointState.velocity {np.asarray(q_dot).tolist()} exceeds {velocity_slack:g} x the joint velocity limits"
        )
    out = (q < np.asarray(lower) - limit_slack) | (q > np.asarray(upper) + limit_slack)
    if out.any():
        raise ValueError(
            f"JointState.position {np.asarray(q).tolist()} is beyond the joint limits by more than "
            f"{limit_slack:g} rad ({[n for n, o in zip(names, out) if o]})"
        )


class ClockGuard:
    """The sim time a node may trust: the last /clock that passed :meth:`accept`.

    rclpy's own time source takes every /clock as it comes (a nanosec >= 1e9, a jump of hours); a node that
    compares stamps with "now" (is this image from the future? has the estimate gone stale?) reads
    :attr:`now_ns` instead, which only a plausible clock moves. A clock earlier than the last one is a restarted
    sim: accepted (``backwards`` counts them), as vs_mobile_target resets its world."""

    def __init__(self, max_jump_ns: int = MAX_CLOCK_JUMP_NS):
        self.max_jump_ns = int(max_jump_ns)
        self.now_ns = 0  # 0: no clock yet (check_not_future then checks nothing)
        self.started = False
        self.backwards = 0

    def accept(self, sec: int, nanosec: int, field: str = "Clock.clock") -> int:
        """The clock's time [ns], now trusted; ``ValueError`` (nothing changed) for a negative time, a nanosec
        outside [0, 1e9) or a jump more than ``max_jump_ns`` ahead of the last accepted clock."""
        check_nanosec(nanosec, field)
        if sec < 0:
            raise ValueError(f"{field} is negative ({sec} s)")
        t_ns = int(sec) * 1_000_000_000 + int(nanosec)
        if self.started and t_ns - self.now_ns > self.max_jump_ns:
            raise ValueError(
                f"{field} {t_ns * 1e-9:.3f} s is {(t_ns - self.now_ns) * 1e-9:.1f} s ahead of the last clock "
                f"(at most {self.max_jump_ns * 1e-9:g} s)"
            )
        if self.started and t_ns < self.now_ns:
            self.backwards += 1
        self.now_ns, self.started = t_ns, True
        return t_ns
