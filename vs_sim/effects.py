"""The sensor after the lens (no rclpy): motion blur over the exposure and the image effects of the cameras.

``MotionBlur`` says which sub-frames an exposure is made of (``exposure_poses``: the head and marker poses
of each and the kernel that smears each over its part); ``StereoCamera.render_exposure`` renders and
averages them. ``ImageEffects`` turns the light collected into the pixels a camera delivers (gain, exposure
change, shot and read noise). Both are off by default; their fields are vs_sim's parameters (``SPECS``).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from vs_interfaces.camera import NEAR_PLANE_M, StereoRig
from vs_interfaces.contract import MARKER_BALLS
from vs_interfaces.params import from_spec, spec_config
from vs_interfaces.se3 import as_se3

from .params import SPECS


@dataclass(frozen=True)
@spec_config(SPECS)
class MotionBlur:
    """Motion blur from the simulated motion itself: the shutter is open for ``exposure`` seconds before
    each frame's stamp, and the image is the mean of K renders at the midpoints of K equal parts of that
    interval, with the head and the marker where the simulation had them then, each render smeared by a box
    of 1/K of the balls' mean image displacement over the exposure (``line_kernel``): for an image motion
    that is a translation over each part this is exactly the box integral over the whole exposure, with K
    renders instead of one per pixel of smear. K grows with the motion: the balls' image path over the
    exposure divided by ``step_px``, at most ``max_subframes``; K = 1 (one render and a small filter) for a
    smear below ``step_px``, and no filter when nothing moves. ``exposure = 0`` is an instantaneous shutter.
    """

    exposure: float = from_spec("exposure_time")
    step_px: float = from_spec("blur_step_px")
    max_subframes: int = from_spec("blur_max_subframes")

    @property
    def active(self) -> bool:
        return self.exposure > 0

    def subframes(self, displacement_px: float) -> int:
        return int(np.clip(np.ceil(displacement_px / self.step_px), 1, self.max_subframes))

    def times(self, t_end: float, k: int) -> np.ndarray:
        """The K sub-frame times: midpoints of K equal parts of [t_end - exposure, t_end]."""
        return t_end - self.exposure + self.exposure * (np.arange(k) + 0.5) / k


@dataclass(frozen=True)
@spec_config(SPECS)
class ImageEffects:
    """The sensor, after the lens and the exposure: all off by default. Deterministic given ``seed`` and the
    frame index. Per camera c and pixel value I (the render, 0..255, as the light collected)::

        S = I · g(t) · gain_c           exposure change g(t) = 1 + a·sin(2π t / brightness_period), both cameras
        out = round(S + sqrt(shot_noise · S) · n1 + noise_std · n2), clipped to 0..255     n1, n2 ~ N(0, 1)

    ``noise_std``: read noise [grey levels], independent per pixel, channel and camera. ``shot_noise``: photon
    (shot) noise, its variance proportional to the signal [grey levels² per grey level, i.e. the gain in
    grey levels per photo-electron]. ``camera_gains``: per-camera RGB gains (left, right), the colour/gain
    difference between two units of the same camcorder. Camera vibration is not faked: it comes from the arm's
    own dynamics (the cameras ride on the simulated link).
    """

    noise_std: float = from_spec("image_noise_std")
    shot_noise: float = from_spec()
    brightness_amplitude: float = from_spec()
    brightness_period: float = from_spec()
    camera_gains: tuple[tuple[float, float, float], ...] = ((1.0, 1.0, 1.0), (1.0, 1.0, 1.0))
    seed: int = from_spec("realism_seed")

    def __post_init__(self):
        # the spec fields are checked against SPECS before this runs (``spec_config``); camera_gains is not
        # a parameter (vs_sim's settings build it from right_camera_gain)
        gains = tuple(tuple(float(x) for x in g) for g in self.camera_gains)
        if len(gains) != 2 or any(len(g) != 3 or not all(np.isfinite(g)) or min(g) <= 0 for g in gains):
            raise ValueError(f"camera_gains must be two RGB triples > 0, got {self.camera_gains}")
        object.__setattr__(self, "camera_gains", gains)

    @property
    def active(self) -> bool:
        return (
            self.noise_std > 0
            or self.shot_noise > 0
            or self.brightness_amplitude > 0
            or any(x != 1.0 for g in self.camera_gains for x in g)
        )

    def apply(self, images: tuple[np.ndarray, ...], t: float, frame_index: int) -> tuple[np.ndarray, ...]:
        """Images (uint8, or float32 from ``render_exposure``) -> uint8 images as the cameras deliver them."""
        if not self.active:
            return tuple(
                img if img.dtype == np.uint8 else np.clip(np.rint(img), 0, 255).astype(np.uint8) for img in images
            )
        g = 1.0 + self.brightness_amplitude * np.sin(2.0 * np.pi * t / self.brightness_period)
        rng = np.random.default_rng([self.seed, frame_index])
        out = []
        for c, img in enumerate(images):
            gain = np.float32(g) * np.asarray(self.camera_gains[min(c, 1)], dtype=np.float32)
            f = img.astype(np.float32) * gain
            if self.shot_noise > 0 or self.noise_std > 0:
                # shot + read noise in one draw: independent Gaussians add their variances
                var = np.float32(self.shot_noise) * np.maximum(f, 0.0) + np.float32(self.noise_std**2)
                f += np.sqrt(var) * rng.standard_normal(img.shape, dtype=np.float32)
            out.append(np.clip(np.rint(f), 0, 255).astype(np.uint8))
        return tuple(out)


def image_motion_px(rig: StereoRig, poses: Sequence[tuple[pin.SE3, pin.SE3 | None]]) -> tuple[float, np.ndarray]:
    """(longest image path [px], mean displacement first -> last [px, (du, dv)]) of the ball centres through
    the (ʷT_C, ʷT_M) poses, in order, in the left camera's ideal image; with no marker pose, of a point fixed
    in the world 1 m in front of the last head pose. Only the balls in front of the camera (``NEAR_PLANE_M``)
    in every pose count, and each path is at most the image's diagonal (a smear as long as the image washes all
    of it out): a ball passing behind the lens has no image to smear, and none would ask for a kernel of
    millions of pixels. (0, 0) when no ball counts."""
    w_T_c_last = as_se3(poses[-1][0])
    anchor = [w_T_c_last.act(np.array([0.0, 0.0, 1.0]))]
    cam = rig.camera.ideal()
    tracks, depths = [], []
    for w_T_c, w_T_m in poses:
        w_p = anchor if w_T_m is None else [as_se3(w_T_m).act(m_p) for m_p in MARKER_BALLS.values()]
        opt = (as_se3(w_T_c) * pin.SE3(np.eye(3), rig.c_p_left)).inverse()
        pts = np.array([opt.act(x) for x in w_p])
        depths.append(pts[:, 2].copy())
        pts[:, 2] = np.maximum(pts[:, 2], NEAR_PLANE_M)
        tracks.append(cam.project(pts))
    seen = np.all(np.array(depths) >= NEAR_PLANE_M, axis=0)
    if not seen.any():
        return 0.0, np.zeros(2)
    tracks = np.array(tracks)[:, seen]  # (poses, points seen, 2)
    diagonal = float(np.hypot(cam.width, cam.height))
    path = np.minimum(np.linalg.norm(np.diff(tracks, axis=0), axis=2).sum(axis=0), diagonal)
    mean_d = (tracks[-1] - tracks[0]).mean(axis=0)
    length = float(np.linalg.norm(mean_d))
    return float(path.max()), mean_d * (diagonal / length) if length > diagonal else mean_d


def line_kernel(d: np.ndarray) -> np.ndarray | None:
    """Normalised 2-D kernel that smears a point-sampled render along d like a box of length |d| px: bilinear
    splats of points along a segment shortened to sqrt(|d|² - 2), because splatting itself adds 1/6 px² of
    variance on average and a box of length L has L²/12; None for |d| < sqrt(2) px (the copies of a render
    that far apart already make a smear of the right spread to within 1/6 px²)."""
    length2 = float(d @ d) - 2.0
    if length2 <= 0.0:
        return None
    d = np.asarray(d, dtype=float) * np.sqrt(length2 / float(d @ d))
    length = float(np.linalg.norm(d))
    half = int(np.ceil(length / 2.0)) + 1
    k = np.zeros((2 * half + 1, 2 * half + 1), np.float32)
    n = int(np.ceil(8 * length)) + 1
    for s in (np.arange(n) + 0.5) / n - 0.5:  # midpoints of n equal parts: the box's own spread
        x, y = half + s * d[0], half + s * d[1]
        x0, y0 = int(np.floor(x)), int(np.floor(y))
        fx, fy = x - x0, y - y0
        k[y0, x0] += (1 - fx) * (1 - fy)
        k[y0, x0 + 1] += fx * (1 - fy)
        k[y0 + 1, x0] += (1 - fx) * fy
        k[y0 + 1, x0 + 1] += fx * fy
    return k / k.sum()


def exposure_poses(
    blur: MotionBlur, rig: StereoRig, pose_at: Callable[[float], tuple[pin.SE3, pin.SE3 | None]], t_end: float
) -> tuple[list[tuple[pin.SE3, pin.SE3 | None]], np.ndarray | None]:
    """The (ʷT_C, ʷT_M) of each sub-frame of the exposure that ends at ``t_end`` and the kernel that smears
    each over its own part of the exposure: K from the balls' image path over the exposure (sampled at its
    start, middle and end), poses from ``pose_at(t)``; the kernel smears by the mean image displacement / K
    (``line_kernel``)."""
    if not blur.active:
        return [pose_at(t_end)], None
    t0 = t_end - blur.exposure
    path, mean_d = image_motion_px(rig, [pose_at(t0), pose_at(0.5 * (t0 + t_end)), pose_at(t_end)])
    k = blur.subframes(path)
    return [pose_at(float(t)) for t in blur.times(t_end, k)], line_kernel(mean_d / k)
