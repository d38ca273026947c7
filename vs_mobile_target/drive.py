"""The robot's description and differential-drive kinematics (no rclpy).

``URDF_PATH`` is the robot's description (like a ``*_description`` package): vs_mobile_target's own PyBullet
world loads it, and any other node may load it too (e.g. vs_sim for a visual of the robot, placed with
``/ground_truth/w_T_r``). ``DriveGeometry.from_urdf`` reads the numbers odometry and control need (wheel
radius, track, marker mount) from that one file with Pinocchio, so they cannot disagree with the model.

Wheel speeds are rim speeds in m/s (V_R, V_L of Eq. 22-23); a wheel's joint rate is V / wheel_radius.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from vs_interfaces.robot import MOBILE_ROBOT_URDF

#: The robot's URDF, shipped with the contract (vs_interfaces/robot/) so vs_sim can draw it without importing us.
URDF_PATH: str = MOBILE_ROBOT_URDF
#: URDF link of Σ_R and of Σ_M (the marker's joining centre, Eq. 20).
BASE_LINK = "mobile_base"
MARKER_LINK = "marker_mount"
CASTER_LINK = "caster"
#: Wheel joints, in the order used everywhere in this package (left, right).
WHEEL_JOINTS: tuple[str, str] = ("wheel_left_joint", "wheel_right_joint")
WHEEL_LINKS: tuple[str, str] = ("wheel_left", "wheel_right")


@dataclass(frozen=True)
class DriveGeometry:
    """Wheel radius r [m] and track b [m] (distance between the wheels' contact lines)."""

    wheel_radius: float
    track: float

    def __post_init__(self) -> None:
        if not (np.isfinite(self.wheel_radius) and self.wheel_radius > 0.0):
            raise ValueError(f"wheel_radius must be positive, got {self.wheel_radius}")
        if not (np.isfinite(self.track) and self.track > 0.0):
            raise ValueError(f"track must be positive, got {self.track}")

    @classmethod
    def from_urdf(cls, path: str = URDF_PATH) -> DriveGeometry:
        """Read r (the radius of the wheels' collision shapes) and b (the wheel joints' y offsets) with
        Pinocchio."""
        model = pin.buildModelFromUrdf(path)
        geom = pin.buildGeomFromUrdf(model, path, pin.COLLISION)
        radii, ys = [], []
        for joint, link in zip(WHEEL_JOINTS, WHEEL_LINKS):
            if not model.existJointName(joint):
                raise ValueError(f"{path}: no joint {joint!r}")
            jid = model.getJointId(joint)
            ys.append(float(model.jointPlacements[jid].translation[1]))
            shapes = [o.geometry for o in geom.geometryObjects if model.frames[o.parentFrame].name == link]
            if len(shapes) != 1 or not hasattr(shapes[0], "radius"):
                raise ValueError(f"{path}: link {link!r} needs exactly one round (sphere/cylinder) collision shape")
            radii.append(float(shapes[0].radius))
        if abs(radii[0] - radii[1]) > 1e-9:
            raise ValueError(f"{path}: the two wheels differ in radius: {radii}")
        return cls(wheel_radius=radii[0], track=ys[0] - ys[1])

    # --- kinematics of the differential drive ----------------------------------------------------------
    def body_to_wheels(self, v: float, omega: float) -> tuple[float, float]:
        """Body twist (forward speed v [m/s], yaw rate ω [rad/s]) -> rim speeds (V_L, V_R) [m/s]."""
        half = 0.5 * self.track
        return v - omega * half, v + omega * half

    def wheels_to_body(self, v_left: float, v_right: float) -> tuple[float, float]:
        """Rim speeds (V_L, V_R) -> (v, ω)."""
        return 0.5 * (v_left + v_right), (v_right - v_left) / self.track


def mount_from_urdf(path: str = URDF_PATH) -> pin.SE3:
    """ᴿT_M as written in the URDF (the fixed frame ``marker_mount`` in ``mobile_base``)."""
    model = pin.buildModelFromUrdf(path)
    if not model.existFrame(MARKER_LINK):
        raise ValueError(f"{path}: no link {MARKER_LINK!r}")
    return model.frames[model.getFrameId(MARKER_LINK)].placement.copy()


def saturate_wheels(v_left: float, v_right: float, max_speed: float) -> tuple[float, float, bool]:
    """Scale both rim speeds by the same factor so that neither exceeds ``max_speed`` (keeps the curvature).

    Returns (V_L, V_R, saturated)."""
    peak = max(abs(v_left), abs(v_right))
    if peak <= max_speed:
        return v_left, v_right, False
    s = max_speed / peak
    return v_left * s, v_right * s, True
