"""Pinhole stereo camera model shared by the renderer (vs_sim) and the recogniser (no rclpy).

Each camera is a pinhole with square pixels and, optionally, lens distortion in ROS's ``plumb_bob`` model
(OpenCV's Brown-Conrady k1, k2, p1, p2, k3; ``D`` as in CameraInfo, all zero = none). A point in the optical
frame goes to normalised x_n = x/z, y_n = y/z, is distorted (``distort_normalised``), then K maps it to
pixels (``normalised_to_pixel``); ``project`` does all of it and agrees with ``cv2.projectPoints`` (tested).
The left and right optical frames sit at ∓ baseline/2 along x_C of the hand/camera frame Σ_C and share its
orientation, so a point ᶜp in Σ_C is at ᶜp + [±b/2, 0, 0] in the left/right optical frame. As in ROS stereo
(REP 104 / CameraInfo), the right camera's projection matrix carries P[0,3] = -fx * baseline in the *left*
camera's frame.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import cv2
import numpy as np
from numpy.typing import ArrayLike

#: The distortion models this suite can render and project (CameraInfo.distortion_model).
DISTORTION_MODELS = ("plumb_bob",)
NO_DISTORTION = (0.0, 0.0, 0.0, 0.0, 0.0)
#: The renderer's near clip plane [m]: nothing nearer the lens is drawn, nor moves in the image for the blur.
NEAR_PLANE_M = 0.02


def check_distortion(model: str, D: Sequence[float], what: str = "distortion") -> tuple[float, ...]:
    """``D`` as a 5-tuple for ``model``; ``ValueError`` for a model we cannot use or a bad D."""
    if model not in DISTORTION_MODELS:
        raise ValueError(f"{what} model {model!r} is not supported (supported: {', '.join(DISTORTION_MODELS)})")
    d = tuple(float(v) for v in D) if len(D) else NO_DISTORTION
    if len(d) != 5 or not all(np.isfinite(d)):
        raise ValueError(f"{what} coefficients for {model} must be 5 finite numbers k1 k2 p1 p2 k3, got {list(D)}")
    return d


@dataclass(frozen=True)
class Pinhole:
    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float
    D: tuple[float, ...] = NO_DISTORTION  # plumb_bob k1, k2, p1, p2, k3
    distortion_model: str = "plumb_bob"

    def __post_init__(self) -> None:
        object.__setattr__(self, "D", check_distortion(self.distortion_model, self.D))

    @classmethod
    def from_hfov(cls, width: int, height: int, hfov_deg: float, D: Sequence[float] = NO_DISTORTION) -> Pinhole:
        if width <= 0 or height <= 0:
            raise ValueError(f"image size must be positive, got {width}x{height}")
        if not 1.0 < hfov_deg < 179.0:
            raise ValueError(f"horizontal field of view must be in (1, 179) degrees, got {hfov_deg}")
        fx = 0.5 * width / np.tan(np.radians(hfov_deg) / 2.0)
        return cls(width, height, fx, fx, (width - 1) / 2.0, (height - 1) / 2.0, tuple(D))

    @property
    def distorted(self) -> bool:
        return any(self.D)

    def ideal(self) -> Pinhole:
        """The same camera without distortion."""
        return Pinhole(self.width, self.height, self.fx, self.fy, self.cx, self.cy)

    def distort_normalised(self, xn: ArrayLike, yn: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        """plumb_bob on normalised coordinates (numpy, any shape): OpenCV's model, as cv2.projectPoints."""
        k1, k2, p1, p2, k3 = self.D
        xn, yn = np.asarray(xn, dtype=float), np.asarray(yn, dtype=float)
        if not self.distorted:
            return xn, yn
        r2 = xn * xn + yn * yn
        radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3))
        xd = xn * radial + 2.0 * p1 * xn * yn + p2 * (r2 + 2.0 * xn * xn)
        yd = yn * radial + p1 * (r2 + 2.0 * yn * yn) + 2.0 * p2 * xn * yn
        return xd, yd

    def normalised_to_pixel(self, xn: ArrayLike, yn: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        """Normalised (undistorted) coordinates -> pixel (u, v), distortion included."""
        xd, yd = self.distort_normalised(xn, yn)
        return self.fx * xd + self.cx, self.fy * yd + self.cy

    def project_cv(self, p_cam: np.ndarray) -> np.ndarray:
        """``project`` by cv2.projectPoints (the reference implementation; points (N, 3) -> (N, 2))."""
        pts = np.asarray(p_cam, dtype=np.float64).reshape(-1, 1, 3)
        uv, _ = cv2.projectPoints(pts, np.zeros(3), np.zeros(3), self.K, np.asarray(self.D, dtype=np.float64))
        return uv.reshape(-1, 2)

    def undistort_pixels(self, uv: np.ndarray) -> np.ndarray:
        """Distorted pixels (N, 2) -> the pixels an ideal camera with the same K sees (cv2.undistortPoints)."""
        pts = np.asarray(uv, dtype=np.float64).reshape(-1, 1, 2)
        if not self.distorted:
            return pts.reshape(-1, 2).copy()
        crit = (cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 50, 1e-9)
        out = cv2.undistortPoints(pts, self.K, np.asarray(self.D, dtype=np.float64), R=None, P=self.K, criteria=crit)
        return out.reshape(-1, 2)

    @property
    def K(self) -> np.ndarray:
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])

    @property
    def vfov_deg(self) -> float:
        return float(np.degrees(2.0 * np.arctan(0.5 * self.height / self.fy)))

    def project(self, p_cam: np.ndarray) -> np.ndarray:
        """Points (..., 3) in this camera's optical frame -> pixel coordinates (..., 2) (u right, v down),
        lens distortion included."""
        p = np.asarray(p_cam, dtype=float)
        z = p[..., 2]
        u, v = self.normalised_to_pixel(p[..., 0] / z, p[..., 1] / z)
        return np.stack([u, v], axis=-1)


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
