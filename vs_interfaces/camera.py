"""Pinhole stereo camera model shared by the renderer (vs_sim) and the recogniser (no rclpy).

Each camera is an ideal pinhole (no distortion) with square pixels. The left and right optical frames sit
at ∓ baseline/2 along x_C of the hand/camera frame Σ_C and share its orientation, so a point ᶜp in Σ_C is
at ᶜp + [±b/2, 0, 0] in the left/right optical frame. As in ROS stereo (REP 104 / CameraInfo), the right
camera's projection matrix carries P[0,3] = -fx * baseline in the *left* camera's frame.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Pinhole:
    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float

    @classmethod
    def from_hfov(cls, width: int, height: int, hfov_deg: float) -> "Pinhole":
        if width <= 0 or height <= 0:
            raise ValueError(f"image size must be positive, got {width}x{height}")
        if not 1.0 < hfov_deg < 179.0:
            raise ValueError(f"horizontal field of view must be in (1, 179) degrees, got {hfov_deg}")
        fx = 0.5 * width / np.tan(np.radians(hfov_deg) / 2.0)
        return cls(width, height, fx, fx, (width - 1) / 2.0, (height - 1) / 2.0)

    @property
    def K(self) -> np.ndarray:
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])

    @property
    def vfov_deg(self) -> float:
        return float(np.degrees(2.0 * np.arctan(0.5 * self.height / self.fy)))

    def project(self, p_cam: np.ndarray) -> np.ndarray:
        """Points (..., 3) in this camera's optical frame -> pixel coordinates (..., 2) (u right, v down)."""
        p = np.asarray(p_cam, dtype=float)
        z = p[..., 2]
        return np.stack([self.fx * p[..., 0] / z + self.cx, self.fy * p[..., 1] / z + self.cy], axis=-1)


@dataclass(frozen=True)
class StereoRig:
    """Two identical pinholes at ∓ baseline/2 along x_C."""

    camera: Pinhole
    baseline: float

    def __post_init__(self) -> None:
        if not np.isfinite(self.baseline) or self.baseline <= 0:
            raise ValueError(f"stereo baseline must be a positive number of metres, got {self.baseline}")

    @property
    def c_p_left(self) -> np.ndarray:
        """Left optical centre in Σ_C."""
        return np.array([-0.5 * self.baseline, 0.0, 0.0])

    @property
    def c_p_right(self) -> np.ndarray:
        return np.array([0.5 * self.baseline, 0.0, 0.0])

    def project(self, c_p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Points (..., 3) in Σ_C -> (left pixels, right pixels), each (..., 2)."""
        c_p = np.asarray(c_p, dtype=float)
        return self.camera.project(c_p - self.c_p_left), self.camera.project(c_p - self.c_p_right)

    def depth_per_pixel_disparity(self, z: float) -> float:
        """Depth change [m] worth one pixel of disparity at depth z: z² / (fx b)."""
        return z * z / (self.camera.fx * self.baseline)

    def projection_matrices(self) -> tuple[np.ndarray, np.ndarray]:
        """ROS-style 3x4 P matrices of the left and right camera (right carries -fx*b in P[0,3])."""
        K = self.camera.K
        P_l = np.hstack([K, np.zeros((3, 1))])
        P_r = P_l.copy()
        P_r[0, 3] = -self.camera.fx * self.baseline
        return P_l, P_r
