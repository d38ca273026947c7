"""The real rig's imperfections, for the renderer and the joint sensors only (no rclpy).

The recogniser and the servo work with the nominal rig: the CameraInfo the sim publishes, the URDF's hand
frame, exact joint angles. The paper's rig differs from it in ways none of them can see, and each is one
parameter here (``rig_*`` in ``params.SPECS``; ``rig:=paper`` switches on the values of ``RIG_PAPER``):

* stereo calibration error: the right camera truly sits ``rig_stereo_error`` (translation [m], rotation
  vector [rad]) off its nominal pose in Σ_C, and both lenses have a focal length ``rig_focal_error``
  (relative) off the calibrated one;
* hand-eye offset: the true camera head Σ_C' is ``rig_hand_eye_offset`` off the URDF's Σ_C;
* a compliant camera mount: the head turns on a torsional spring and damper about the mount point, driven
  by the hand's own accelerations (``MountVibration``: base-excited second-order dynamics integrated at the
  physics rate from the hand's motion as PyBullet simulates it);
* interlaced fields: the odd rows of each image are exposed 1/60 s before the even rows (NTSC camcorder);
* latency jitter: each command's image-to-pose time varies by up to ``rig_latency_jitter`` (lockstep);
* encoder quantisation: the published joint angles are multiples of ``rig_encoder_resolution``.

Every effect shows only in the images or the joint states; the ground truth (``/ground_truth/*``) stays
that of the nominal hand frame, which is what the servo moves.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from vs_interfaces.params import from_spec, spec_config

from .params import SPECS

#: One field of an NTSC camcorder: the odd rows are exposed this long before the even rows [s].
FIELD_PERIOD_S = 1.0 / 60.0


def se3_from_vector(v: Sequence[float] | np.ndarray) -> pin.SE3:
    """[x, y, z, rx, ry, rz] (m, rotation vector in rad) -> SE3."""
    v = np.asarray(v, dtype=float).reshape(6)
    return pin.SE3(pin.exp3(v[3:]), v[:3])


@dataclass(frozen=True)
@spec_config(SPECS)
class RigConfig:
    """The rig's imperfections (their parameters: ``params.SPECS``, ``rig_*``); all off by default."""

    stereo_error: tuple[float, ...] = from_spec("rig_stereo_error")
    focal_error: float = from_spec("rig_focal_error")
    hand_eye_offset: tuple[float, ...] = from_spec("rig_hand_eye_offset")
    mount_frequency: float = from_spec("rig_mount_frequency")
    mount_damping: float = from_spec("rig_mount_damping")
    mount_lever: tuple[float, ...] = from_spec("rig_mount_lever")
    interlace: bool = from_spec("rig_interlace")
    latency_jitter: float = from_spec("rig_latency_jitter")
    encoder_resolution: float = from_spec("rig_encoder_resolution")
    seed: int = from_spec("realism_seed")

    @property
    def c_T_head(self) -> pin.SE3:
        """ᶜT_C': the true camera head in the nominal hand frame Σ_C (the hand-eye offset)."""
        return se3_from_vector(self.hand_eye_offset)

    @property
    def right_error(self) -> pin.SE3:
        """The right optical frame's true pose in its calibrated one."""
        return se3_from_vector(self.stereo_error)

    @property
    def moves_the_head(self) -> bool:
        """Whether the cameras truly sit elsewhere than the hand frame says (offset or mount)."""
        return bool(np.any(self.hand_eye_offset)) or self.mount_frequency > 0.0


class MountVibration:
    """The camera head on a compliant mount: a rigid body turning on a torsional spring-damper about the mount
    point, the hand's accelerations its only input.

    The head's centre of mass sits ``lever`` [m] from the mount point (in Σ_C). With its inertia about the
    mount I = m |r|² (a point mass), the small rotation θ of the head relative to the hand obeys
    I θ̈ + c θ̇ + k θ = -I α - m r × a, i.e.

        θ̈ + 2 ζ ω_n θ̇ + ω_n² θ = -α - (r × a) / |r|²

    with a, α the hand's linear and angular acceleration in Σ_C (gravity excluded: the static sag is part of
    the hand-eye calibration), ω_n = 2π ``frequency``, ζ = ``damping``. Integrated by semi-implicit Euler at
    the physics step (stable for ω_n dt < 2: 1200 Hz physics allows up to ~380 Hz). ``frequency = 0``: rigid.
    """

    def __init__(self, frequency: float, damping: float, lever: Sequence[float], dt: float):
        self.omega = 2.0 * np.pi * float(frequency)
        self.zeta = float(damping)
        self.lever = np.asarray(lever, dtype=float).reshape(3)
        self.dt = float(dt)
        if self.active and not np.any(self.lever):
            raise ValueError("rig_mount_lever must be non-zero when rig_mount_frequency > 0")
        if self.active and self.omega * self.dt >= 2.0:
            raise ValueError(
                f"rig_mount_frequency {frequency} Hz is too high for the physics step {dt} s (need 2 pi f dt < 2)"
            )
        self.reset()

    @property
    def active(self) -> bool:
        return self.omega > 0.0

    def reset(self) -> None:
        self.theta = np.zeros(3)
        self.theta_dot = np.zeros(3)
        self._w_T_c: pin.SE3 | None = None  # the hand at the previous step
        self._twist: np.ndarray | None = None  # the hand's velocity [v; ω] in Σ_C over the previous step

    def step(self, w_T_c: pin.SE3) -> None:
        """One physics step, given the hand frame ʷT_C after it (as PyBullet simulates it)."""
        if not self.active:
            return
        prev, self._w_T_c = self._w_T_c, pin.SE3(w_T_c)
        if prev is None:
            return
        twist = pin.log6(prev.actInv(w_T_c)).vector / self.dt  # the hand's velocity in Σ_C
        last, self._twist = self._twist, twist
        if last is None:
            return
        acc = (twist - last) / self.dt
        a, alpha = acc[:3], acc[3:]
        r = self.lever
        drive = -alpha - np.cross(r, a) / float(r @ r)
        self.theta_dot = self.theta_dot + self.dt * (
            drive - 2.0 * self.zeta * self.omega * self.theta_dot - self.omega**2 * self.theta
        )
        self.theta = self.theta + self.dt * self.theta_dot

    def c_T_head(self) -> pin.SE3:
        """The head's displacement on its mount: a rotation θ about the mount point."""
        return pin.SE3(pin.exp3(self.theta), np.zeros(3))

    def state(self) -> list[float]:
        """θ, θ̇, the previous hand pose (16 numbers) and twist: what the next steps depend on ([] if rigid)."""
        if not self.active:
            return []
        pose = [] if self._w_T_c is None else self._w_T_c.homogeneous.flatten().tolist()
        twist = [] if self._twist is None else self._twist.tolist()
        return [*self.theta.tolist(), *self.theta_dot.tolist(), float(len(pose)), *pose, *twist]

    def restore(self, values: Sequence[float]) -> None:
        self.reset()
        vals = [float(x) for x in values]
        if not self.active or not vals:
            return
        self.theta, self.theta_dot = np.array(vals[0:3]), np.array(vals[3:6])
        n = int(vals[6])
        if n:
            self._w_T_c = pin.SE3(np.array(vals[7 : 7 + n]).reshape(4, 4))
        rest = vals[7 + n :]
        self._twist = np.array(rest) if len(rest) == 6 else None


def quantise(q: np.ndarray, resolution: float) -> np.ndarray:
    """Joint angles as an incremental encoder of ``resolution`` [rad per count] reports them (0: exact)."""
    if resolution <= 0.0:
        return q
    return np.round(np.asarray(q, dtype=float) / resolution) * resolution


def latency_jitter_steps(seed: int, stamp_step: int, jitter_s: float, rate: int) -> int:
    """Extra physics steps of the command answering the frame at ``stamp_step``: uniform in [0, jitter_s],
    deterministic per frame (the same run gives the same jitter)."""
    if jitter_s <= 0.0:
        return 0
    u = np.random.default_rng([int(seed), int(stamp_step), 0x7A1]).random()
    return int(np.floor(u * jitter_s * rate + 0.5))


def interlace(even: np.ndarray, odd: np.ndarray) -> np.ndarray:
    """One frame from two fields: rows 0, 2, 4 ... from ``even`` (exposed at the stamp), rows 1, 3, 5 ... from
    ``odd`` (exposed ``FIELD_PERIOD_S`` earlier)."""
    out = even.copy()
    out[1::2] = odd[1::2]
    return out
