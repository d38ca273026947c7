"""What vs_sim's camera imperfections cost to render (issue #13.4), as CPU-time ratios against the plain
renderer, measured in one process with the two configurations interleaved frame by frame (A B A B ...), so
the ratio holds when the shared machine's speed drifts. Per stereo pair at 320x240, the E1 start pose:

* true-sphere balls (icosphere, 3 x 1280 triangles) vs PyBullet's GEOM_SPHERE;
* lens distortion (render with a margin + one cv2.remap per image);
* sensor effects (shot + read noise, exposure change, right-camera gain);
* motion blur: K renders per exposure, K = image path / blur_step_px: the cost at blur lengths of 0 (still),
  2, 5 and 10 px (the head translating along x_C at the speed that gives that smear in 1/60 s).

    .venv/bin/python benchmarks/bench_camera_effects.py     # writes benchmarks/results/camera_effects.json
"""
from __future__ import annotations

import argparse
import sys
import time

import numpy as np
import pinocchio as pin

from vs_interfaces.provenance import LoadSampler, write_result
from vs_interfaces.se3 import psi_to_se3
from vs_sim.params import REALISTIC
from vs_sim.render import ImageEffects, MarkerScene, MotionBlur

E1_START = [-0.07, 0.07, 1.0, 0.1, -0.2, 0.12]
OUT = "benchmarks/results/camera_effects.json"


def frame_fn(scene: MarkerScene, speed: float):
    """A function rendering one frame of the scene with the head moving along x_C at ``speed`` [m/s]."""
    c_T_m = psi_to_se3(E1_START)
    w_T_c1 = scene.w_T_c
    w_T_m = w_T_c1 * c_T_m
    x_c = w_T_c1.rotation[:, 0]

    def pose_at(t):
        return pin.SE3(w_T_c1.rotation, w_T_c1.translation + x_c * speed * t), w_T_m

    return lambda: scene.render_motion(pose_at, 0.0)


def ratio(a, b, n: int) -> dict:
    """CPU time per frame of a and b, interleaved, and the median of the pairwise ratios a/b."""
    a(), b()  # warm-up
    ta, tb = [], []
    for _ in range(n):
        for f, acc in ((a, ta), (b, tb)):
            c0 = time.thread_time()
            f()
            acc.append(time.thread_time() - c0)
    ta, tb = np.array(ta), np.array(tb)
    return {"a_ms_median": round(float(np.median(ta)) * 1e3, 2), "b_ms_median": round(float(np.median(tb)) * 1e3, 2),
            "ratio_median": round(float(np.median(ta / tb)), 3), "ratio_min": round(float((ta / tb).min()), 3),
            "ratio_max": round(float((ta / tb).max()), 3), "pairs": n}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("-n", type=int, default=20, help="frame pairs per comparison")
    ap.add_argument("--out", default=OUT)
    a = ap.parse_args()
    exposure = 1.0 / 60.0
    figures: dict = {"image_size": [320, 240], "pose_c_psi_m": E1_START, "exposure_s": exposure}
    with LoadSampler() as load:
        with MarkerScene() as plain, MarkerScene(sphere_subdivisions=None) as old:
            base = frame_fn(plain, 0.0)
            figures["true_sphere_vs_geom_sphere"] = ratio(base, frame_fn(old, 0.0), a.n)
            with MarkerScene(distortion=REALISTIC["distortion_coeffs"]) as dist:
                figures["distortion"] = ratio(frame_fn(dist, 0.0), base, a.n)
                figures["distortion"]["margin_px"] = dist.stereo.margin
            fx = ImageEffects(noise_std=REALISTIC["image_noise_std"], shot_noise=REALISTIC["shot_noise"],
                              brightness_amplitude=REALISTIC["brightness_amplitude"],
                              camera_gains=((1, 1, 1), REALISTIC["right_camera_gain"]))
            with MarkerScene(effects=fx) as noisy:
                figures["sensor_effects"] = ratio(frame_fn(noisy, 0.0), base, a.n)
            figures["motion_blur"] = {}
            with MarkerScene(blur=MotionBlur(exposure=exposure)) as blurred:
                fx_px = blurred.camera.fx
                for length_px in (0.0, 2.0, 5.0, 10.0):
                    speed = length_px / (fx_px / 1.0 * exposure)  # smear of a point at 1 m
                    r = ratio(frame_fn(blurred, speed), base, a.n)
                    r["head_speed_m_s"] = round(speed, 4)
                    figures["motion_blur"][f"{length_px:g}px"] = r
    for k, v in figures.items():
        print(k, v)
    write_result(a.out, figures, load=load, command=sys.argv)
    print(f"wrote {a.out}")


if __name__ == "__main__":
    main()
