"""The classical baseline, for comparison only (no rclpy): colour segmentation with OpenCV, ball
centroids, stereo triangulation, and a rigid fit of the three points -- the estimator a reviewer would
ask about. It is what the 1-Step GA is measured against; it is not used by it.

Per image and ball colour: HSV thresholds (``cv2.cvtColor`` + ``cv2.inRange``; hue within
``hue_tolerance`` degrees of the ball's nominal hue, saturation >= ``min_saturation``, value >=
``min_value``), the largest connected component of at least ``min_area`` pixels
(``cv2.connectedComponentsWithStats``), its centroid (sub-pixel: the mean of the component's pixel
coordinates). Then per ball: the left/right centroids must agree in v within ``max_epipolar`` px
(rectified rig), are triangulated with the two projection matrices (``cv2.triangulatePoints``) into Σ_C,
and the model's three ball centres are fitted to the three points by the least-squares rotation and
translation (Kabsch / Umeyama via SVD). The estimate is invalid when a ball is missing in either image,
the epipolar check fails or the fit's RMS residual exceeds ``max_residual``.

Known limits (why the paper matches a model instead): a thresholded mask loses the edge's sub-pixel
information, a partly hidden ball moves its centroid, the thresholds depend on the lighting, and three
points leave no redundancy to reject an outlier.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from vs_interfaces.camera import StereoRig
from vs_interfaces.params import from_spec, spec_config

from .model import BALL_RGB, M_P_BALLS
from .params import SPECS


@dataclass(frozen=True)
@spec_config(SPECS)
class BaselineConfig:
    """Defaults and ranges: the ``baseline_*`` parameters of ``params.SPECS`` (checked on construction)."""

    hue_tolerance: float = from_spec("baseline_hue_tolerance")  #: degrees (OpenCV hue is 0..180 for 0..360°)
    min_saturation: int = from_spec("baseline_min_saturation")  #: 0..255
    min_value: int = from_spec("baseline_min_value")  #: 0..255
    min_area: int = from_spec("baseline_min_area")  #: pixels of the largest component
    max_epipolar: float = from_spec("baseline_max_epipolar")  #: px, |v_left - v_right|
    max_residual: float = from_spec("baseline_max_residual")  #: m, RMS of the rigid fit

    def validate(self) -> BaselineConfig:
        return self  # each field's range: params.SPECS, checked on construction


def _hue_of(rgb) -> float:
    """OpenCV hue (0..180) of an RGB colour."""
    px = np.uint8([[list(rgb)]])
    return float(cv2.cvtColor(px, cv2.COLOR_RGB2HSV)[0, 0, 0])


def rigid_fit(model: np.ndarray, measured: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
    """Least-squares R, t with measured ≈ R model + t (Kabsch); returns (R, t, RMS residual)."""
    cm, cs = model.mean(axis=0), measured.mean(axis=0)
    H = (model - cm).T @ (measured - cs)
    U, _, Vt = np.linalg.svd(H)
    D = np.diag([1.0, 1.0, np.sign(np.linalg.det(Vt.T @ U.T))])  # a rotation, not a reflection
    R = Vt.T @ D @ U.T
    t = cs - R @ cm
    res = measured - (model @ R.T + t)
    return R, t, float(np.sqrt((res**2).sum(axis=1).mean()))


@dataclass(frozen=True)
class BaselineResult:
    found: bool  #: all three balls in both images, epipolar check passed
    c_R_m: np.ndarray | None
    c_r_m: np.ndarray | None
    residual: float  #: RMS of the rigid fit [m] (inf if not found)
    centroids: np.ndarray  #: (2 cameras, 3 balls, 2) pixel centroids, NaN where not found
    reason: str  #: empty when found


class Baseline:
    def __init__(self, rig: StereoRig, config: BaselineConfig = BaselineConfig()):
        self.rig = rig
        self.config = config.validate()
        self.P_left, self.P_right = rig.projection_matrices()
        self._hues = [_hue_of(c) for c in BALL_RGB]

    def masks(self, image: np.ndarray) -> list[np.ndarray]:
        """One binary mask (uint8 0/255) per ball colour."""
        cfg = self.config
        hsv = cv2.cvtColor(image, cv2.COLOR_RGB2HSV)
        tol = cfg.hue_tolerance / 2.0  # degrees -> OpenCV hue units
        out = []
        for h in self._hues:
            lo, hi = h - tol, h + tol
            m = cv2.inRange(hsv, (max(0.0, lo), cfg.min_saturation, cfg.min_value), (min(180.0, hi), 255, 255))
            if lo < 0:  # red wraps around 0
                m |= cv2.inRange(hsv, (180.0 + lo, cfg.min_saturation, cfg.min_value), (180, 255, 255))
            if hi > 180:
                m |= cv2.inRange(hsv, (0, cfg.min_saturation, cfg.min_value), (hi - 180.0, 255, 255))
            out.append(m)
        return out

    def centroids(self, image: np.ndarray) -> np.ndarray:
        """(3, 2) centroid (u, v) of the largest component of each colour, NaN when none is big enough."""
        out = np.full((3, 2), np.nan)
        for k, m in enumerate(self.masks(image)):
            n, _, stats, cents = cv2.connectedComponentsWithStats(m, connectivity=8)
            if n <= 1:
                continue
            j = 1 + int(np.argmax(stats[1:, cv2.CC_STAT_AREA]))
            if stats[j, cv2.CC_STAT_AREA] >= self.config.min_area:
                out[k] = cents[j]
        return out

    def estimate(self, left: np.ndarray, right: np.ndarray) -> BaselineResult:
        cents = np.stack([self.centroids(left), self.centroids(right)])
        if np.any(np.isnan(cents)):
            missing = [
                f"{side} {name}"
                for side, c in zip(("left", "right"), cents)
                for name, p in zip(("red", "green", "blue"), c)
                if np.isnan(p[0])
            ]
            return BaselineResult(False, None, None, np.inf, cents, "not found: " + ", ".join(missing))
        dv = np.abs(cents[0, :, 1] - cents[1, :, 1])
        if np.any(dv > self.config.max_epipolar):
            return BaselineResult(
                False,
                None,
                None,
                np.inf,
                cents,
                f"epipolar check failed: |v_left - v_right| = {np.round(dv, 2).tolist()} px",
            )
        X = cv2.triangulatePoints(self.P_left, self.P_right, cents[0].T.copy(), cents[1].T.copy())
        left_p = (X[:3] / X[3]).T  # in the left optical frame
        c_p = left_p + self.rig.c_p_left  # in Σ_C
        if np.any(c_p[:, 2] <= 0):
            return BaselineResult(False, None, None, np.inf, cents, "triangulated behind the cameras")
        R, t, res = rigid_fit(M_P_BALLS, c_p)
        if res > self.config.max_residual:
            return BaselineResult(
                False,
                R,
                t,
                res,
                cents,
                f"rigid fit residual {res * 1e3:.1f} mm > {self.config.max_residual * 1e3:.1f} mm",
            )
        return BaselineResult(True, R, t, res, cents, "")
