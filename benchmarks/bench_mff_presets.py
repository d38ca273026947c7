"""How much motion feed-forward helps each GA preset: the camera moves with known q, q_dot, the marker is still,
the images come from vs-sim's realistic cameras (``realistic:=true``); ``ga_preset`` paper and suite, MFF on/off.

    .venv/bin/python benchmarks/bench_mff_presets.py               # -> benchmarks/results/bench_mff_presets.json
    .venv/bin/python benchmarks/bench_mff_presets.py --write-docs  # the README table from the JSON
    .venv/bin/python benchmarks/bench_mff_presets.py --quick       # 1 sweep, 2 seeds, no JSON

Protocol (``bench_recognition.bench_mff``'s, with presets and realistic images): the marker still at E1's start
(ᶜψ_M = [-70, 70, 1000 mm, 0.1, -0.2, 0.12]); the population starts around the truth (``bench_bias.start_near``:
the plain paper GA rarely finds the marker from a random population, and this benchmark is about tracking) and
the hand holds still for 60 frames; then one 2 s period of a cosine hand sweep (60 frames at 30 fps) with known q,
q_dot fed forward by Eq. (3) (q(t_k-1), q_dot(t_k-1)) or not. Figures over the last 50 moving frames, pooled over
the seeds, and F̄ (Eq. 14: the mean best fitness) per seed, mean ± std. Sweeps: peak 0.2 m/s along x_C; 20 deg/s
about -y_C; both; 0.1 m/s + 10 deg/s.
"""

from __future__ import annotations

import sys
from pathlib import Path

import measure_cli
import numpy as np
from bench_bias import start_near
from bench_recognition import E1_START, errors, sweep

from vs_interfaces.kinematics import Q_E0, ArmKinematics
from vs_interfaces.provenance import provenance_line, read_result, replace_block
from vs_interfaces.se3 import psi_to_se3, se3_to_psi
from vs_recognition import presets
from vs_recognition.mff import Motion
from vs_recognition.recogniser import Recogniser
from vs_sim.scene import MarkerScene
from vs_sim.settings import build as sim_settings

HERE = Path(__file__).resolve().parent
RESULT = HERE / "results" / "bench_mff_presets.json"
README = HERE.parent / "vs_recognition" / "README.md"
SWEEPS = ((0.2, 0.0), (0.0, 20.0), (0.2, 20.0), (0.1, 10.0))
DT, N_STILL, N_MOVE, SKIP = 1.0 / 30.0, 60, 60, 10


def realistic_scene() -> tuple[MarkerScene, dict]:
    """A MarkerScene with exactly the cameras vs-sim's ``realistic:=true`` gives: its image effects (noise,
    exposure, right-camera gain), its motion blur over the exposure and its lens distortion (which the
    recogniser's rig then carries, as it would from the CameraInfo)."""
    cfg = sim_settings({"realistic": True}).config
    scene = MarkerScene(effects=cfg.effects, blur=cfg.blur, distortion=cfg.distortion)
    return scene, {"effects": repr(cfg.effects), "blur": repr(cfg.blur), "distortion": list(cfg.distortion)}


def q_at(qs: np.ndarray, qds: np.ndarray, t: float) -> np.ndarray:
    """The sweep's joint angles at time t [s] from its start (constant q_dot within each frame interval)."""
    if t <= 0.0:
        return qs[0]
    k = min(int(np.floor(t / DT)), len(qs) - 1)
    return qs[k] + qds[k] * (t - k * DT)


def measure(sweeps, seeds) -> dict:
    kin = ArmKinematics()
    rows = []
    scene, cameras = realistic_scene()
    with scene:
        w_T_m = kin.w_T_c(Q_E0) * psi_to_se3(E1_START)
        still = [scene.render_motion(lambda t: (kin.w_T_c(Q_E0), w_T_m), k * DT) for k in range(N_STILL)]
        for v, w_deg in sweeps:
            qs, qds = sweep(kin, N_MOVE, v, w_deg, DT)
            t0 = N_STILL * DT  # the sweep starts at frame N_STILL; the exposure of frame k ends at t0 + k DT
            frames = [
                scene.render_motion(lambda t: (kin.w_T_c(q_at(qs, qds, t - t0)), w_T_m), t0 + k * DT)
                for k in range(N_MOVE)
            ]
            truth = [se3_to_psi(kin.w_T_c(qk).inverse() * w_T_m) for qk in qs]
            path = np.array([t[:3] for t in truth])
            for preset in presets.GA_PRESETS:
                for use_mff in (True, False):
                    errs, angs, valid, fbar = [], [], [], []
                    for seed in seeds:
                        ga, fit = presets.configs(preset, seed=seed)
                        rec = Recogniser(scene.rig, ga, fit)
                        start_near(rec, E1_START, seed)
                        for images in still:
                            rec.step(*images)
                        fs = []
                        for k in range(N_MOVE):
                            qp, qdp = (Q_E0, np.zeros(7)) if k == 0 else (qs[k - 1], qds[k - 1])
                            motion = Motion(kin.w_T_c(qp).rotation, kin.w_J_c(qp), qdp, DT) if use_mff else None
                            e = rec.step(*frames[k], motion)
                            if k >= SKIP:
                                d, a = errors(e.psi, truth[k])
                                errs.append(float(np.linalg.norm(d)))
                                angs.append(a)
                                valid.append(bool(e.valid))
                                fs.append(e.fitness)
                        fbar.append(float(np.mean(fs)))
                    row = {
                        "v": v,
                        "w_deg": w_deg,
                        "preset": preset,
                        "mff": use_mff,
                        "marker_travel_mm": float(np.ptp(path[:, 0]) * 1e3),
                        "marker_speed": float(np.linalg.norm(np.diff(path, axis=0), axis=1).max() / DT),
                        "pos_median_mm": float(np.median(errs) * 1e3),
                        "pos_p90_mm": float(np.percentile(errs, 90) * 1e3),
                        "ang_median_deg": float(np.median(angs)),
                        "valid_pct": float(np.mean(valid) * 100),
                        "fbar_mean": float(np.mean(fbar)),
                        "fbar_std": float(np.std(fbar)),
                    }
                    rows.append(row)
                    print(
                        f"  {v:.1f} m/s + {w_deg:4.0f} deg/s  {preset:5s} MFF {'on ' if use_mff else 'off'}: "
                        f"pos median {row['pos_median_mm']:6.2f} mm p90 {row['pos_p90_mm']:6.2f}; ang "
                        f"{row['ang_median_deg']:5.2f} deg; F̄ {row['fbar_mean']:.3f} ± {row['fbar_std']:.3f}; "
                        f"valid {row['valid_pct']:5.1f} %",
                        flush=True,
                    )
    return {
        "rows": rows,
        "seeds": list(seeds),
        "cameras": cameras,
        "frames": {"still": N_STILL, "moving": N_MOVE, "skipped": SKIP},
    }


def table(doc: dict) -> str:
    f = doc["figures"]
    cams = f["cameras"]
    lines = [
        f"MFF with each GA preset (`benchmarks/bench_mff_presets.py`; realistic cameras: "
        f"`{cams['effects']}`, blur `{cams.get('blur', 'none')}`, lens D {cams.get('distortion', 'none')}; "
        f"{len(f['seeds'])} seeds; F̄ mean ± std over the seeds; errors pooled):",
        "",
        "| hand sweep (peak) | preset | MFF | position error median / p90 [mm] | orientation median [deg] | "
        "F̄ | valid |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in f["rows"]:
        lines.append(
            f"| {r['v']:.1f} m/s + {r['w_deg']:.0f} °/s | {r['preset']} | {'on' if r['mff'] else 'off'} | "
            f"{r['pos_median_mm']:.2f} / {r['pos_p90_mm']:.2f} | {r['ang_median_deg']:.2f} | "
            f"{r['fbar_mean']:.3f} ± {r['fbar_std']:.3f} | {r['valid_pct']:.0f} % |"
        )
    lines += ["", f"({provenance_line(doc)}.)"]
    return "\n".join(lines)


BLOCK = "bench_mff_presets"  # <!-- bench_mff_presets:begin --> ... :end -->


def write_docs() -> None:
    doc = read_result(RESULT)
    replace_block(README, BLOCK, table(doc), missing="append")
    print(f"wrote the MFF table into {README}")


def main() -> int:
    a = measure_cli.parser(__doc__).parse_args()
    if a.write_docs:
        write_docs()
        return 0
    sweeps, seeds = (SWEEPS[2:3], range(2)) if a.quick else (SWEEPS, range(3))
    return measure_cli.measure_and_write(RESULT, lambda: measure(sweeps, seeds), quick=a.quick)


if __name__ == "__main__":
    sys.exit(main())
