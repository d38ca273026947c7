"""Still-camera recognition error at the E2 start pose, on vs_sim's images (issue #13.1).

The camera does not move; the GA starts from a random population and runs one generation per frame on the
same stereo pair. After it has settled (frames 60-149) the estimate's mean error per axis is the static bias
of recogniser + images. Run once with the true-sphere balls vs_sim draws now and once with PyBullet's own
GEOM_SPHERE (a 42-vertex polyhedron inscribed in the ball: 7 % less silhouette area), which isolates what
the renderer's sphere did to the estimate.

    .venv/bin/python benchmarks/bench_still_camera.py            # writes benchmarks/results/still_camera_e2.json
"""
from __future__ import annotations

import argparse
import sys

import numpy as np

from vs_interfaces.provenance import LoadSampler, write_result
from vs_interfaces.se3 import psi_to_se3
from vs_recognition.ga import GAConfig
from vs_recognition.recogniser import Recogniser
from vs_sim.render import SPHERE_SUBDIVISIONS, MarkerScene

E2_START = np.array([0.0, 0.070, 1.300, 0.0, 0.0, 0.0])  # ᶜψ_M at E2's start [m, rad]
AXES = ("x_mm", "y_mm", "z_mm", "eps1", "eps2", "eps3")
OUT = "benchmarks/results/still_camera_e2.json"


def settled_error(scene: MarkerScene, psi: np.ndarray, seed: int, frames: int, tail_from: int) -> dict:
    left, right = scene.render(psi_to_se3(psi))
    rec = Recogniser(scene.rig, GAConfig(seed=seed))
    errs, fit, valid = [], [], []
    for k in range(frames):
        e = rec.step(left, right)
        if k >= tail_from:
            errs.append(np.asarray(e.psi) - psi)
            fit.append(e.fitness)
            valid.append(e.valid)
    errs = np.array(errs) * np.array([1e3, 1e3, 1e3, 1, 1, 1])
    return {"mean": dict(zip(AXES, errs.mean(axis=0).round(5).tolist())),
            "std_over_frames": dict(zip(AXES, errs.std(axis=0).round(5).tolist())),
            "fitness_mean": round(float(np.mean(fit)), 4), "valid_fraction": float(np.mean(valid))}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--frames", type=int, default=150)
    ap.add_argument("--tail-from", type=int, default=60)
    ap.add_argument("--out", default=OUT)
    a = ap.parse_args()
    results = {"pose_c_psi_m": E2_START.tolist(), "image_size": [320, 240], "frames": a.frames,
               "tail_from": a.tail_from, "seeds": list(range(a.seeds)), "spheres": {}}
    with LoadSampler() as load:
        for label, sub in (("true_sphere", SPHERE_SUBDIVISIONS), ("pybullet_geom_sphere", None)):
            with MarkerScene(sphere_subdivisions=sub) as scene:
                runs = [settled_error(scene, E2_START, s, a.frames, a.tail_from) for s in range(a.seeds)]
            means = np.array([[r["mean"][k] for k in AXES] for r in runs])
            results["spheres"][label] = {
                "sphere_subdivisions": sub, "per_seed": runs,
                "mean_over_seeds": dict(zip(AXES, means.mean(axis=0).round(5).tolist())),
                "std_over_seeds": dict(zip(AXES, means.std(axis=0, ddof=1).round(5).tolist())),
            }
            m, sd = results["spheres"][label]["mean_over_seeds"], results["spheres"][label]["std_over_seeds"]
            print(f"{label:22s} " + "  ".join(f"{k} {m[k]:+.4f}±{sd[k]:.4f}" for k in AXES))
    write_result(a.out, results, load=load, command=sys.argv)
    print(f"wrote {a.out}")


if __name__ == "__main__":
    main()
