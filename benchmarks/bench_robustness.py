"""Robustness sweeps of the recogniser: convergence rate, error and fitness versus image noise, blur, brightness, one
ball occluded, the marker partly outside the view and the marker leaving the view and returning -- for
``ga_preset`` paper and suite, with and without MFF, and the OpenCV baseline beside them.

    .venv/bin/python benchmarks/bench_robustness.py               # -> benchmarks/results/bench_robustness.json
    .venv/bin/python benchmarks/bench_robustness.py --write-docs  # README table + plot from the JSON
    .venv/bin/python benchmarks/bench_robustness.py --quick       # 1 pose, 2 seeds, no JSON

Two measurements per condition, at each of ``POSES`` (``--poses 1``: the first only, to fit a loaded machine), 3
seeds:

* **tracking** (the servo's situation): the population starts uniform in a box around the truth (±30 mm x, y,
  ±50 mm z, ±0.05 ε; ``bench_bias.start_near``); 30 frames with the hand still, then one 2 s period of a cosine
  hand sweep (peak 0.1 m/s along x_C and 10 deg/s about -y_C, 60 frames at 30 fps) with known q, q_dot
  (Eq. 3; MFF on or off). "locked" = within 10 mm / 2 deg at the last frame (valid or not: with a ball
  occluded the best F cannot reach valid_threshold); error = median position
  error and fitness = mean best F over the 60 moving frames. The baseline runs on the same frames (no state; it
  counts as locked only when it also found all balls).
* **acquisition** (the search): the GA from a random population on the still camera for 100 frames; converged =
  within 10 mm / 2 deg over the last 30 frames. MFF plays no part on a still camera.

Conditions (each applied to the rendered frames; one at a time): Gaussian noise std 5/20 grey levels; a
horizontal motion blur (box kernel) of 5/15 px; brightness (every channel scaled, clipped) x0.5/x1.5;
the blue ball covered by a grey disc 1.3 x its apparent radius; the marker shifted so that the centre of its
outermost ball sits on the image edge (half that ball outside the view); the marker leaving the view and
returning (tracking only: one 4 s period of a sinusoidal hand turn of ±30 deg about -y_C -- the marker leaves
the view fully to one side for about 0.9 s and all but one ball to the other -- then 30 still frames; "locked"
at the end = re-acquired; its error is dominated by the frames without the marker). Results: mean ± std over the seeds.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import cv2
import measure_cli
import numpy as np
import pinocchio as pin
from bench_bias import start_near
from bench_recognition import sweep

from vs_interfaces.kinematics import Q_E0, ArmKinematics
from vs_interfaces.provenance import provenance_line, read_result, replace_block
from vs_interfaces.se3 import psi_to_se3, se3_to_psi
from vs_recognition import presets
from vs_recognition.mff import Motion
from vs_recognition.model import ball_centres
from vs_recognition.recogniser import BaselineRecogniser, Recogniser
from vs_sim.scene import MarkerScene

HERE = Path(__file__).resolve().parent
RESULT = HERE / "results" / "bench_robustness.json"
PLOT = HERE / "results" / "bench_robustness.png"
README = HERE.parent / "vs_recognition" / "README.md"
POS_TOL, ANG_TOL = 0.010, 2.0
DT = 1.0 / 30.0
POSES = (np.array([0.02, 0.03, 1.0, 0.08, -0.1, 0.05]), np.array([-0.03, 0.05, 1.3, -0.05, 0.12, -0.04]))

CONDITIONS: list[tuple[str, str, float]] = [("clean", "clean", 0.0)]
CONDITIONS += [(f"noise {s:g}", "noise", s) for s in (5.0, 20.0)]
CONDITIONS += [(f"blur {n:g} px", "blur", n) for n in (5.0, 15.0)]
CONDITIONS += [(f"brightness x{g:g}", "brightness", g) for g in (0.5, 1.5)]
CONDITIONS += [
    ("one ball occluded", "occlude", 0.0),
    ("partly outside", "partial", 0.0),
    ("leaves and returns", "leave", 0.0),
]


def err(psi, truth):
    d = np.linalg.norm(psi[:3] - truth[:3])
    a = np.degrees(np.linalg.norm(pin.log3(psi_to_se3(truth).rotation.T @ psi_to_se3(psi).rotation)))
    return float(d), float(a)


def degrade(images, kind, level, truth, rig, frame):
    """The condition applied to one rendered pair (``truth``: ᶜψ_M of the frame, used to place the occluder)."""
    if kind == "noise":
        rng = np.random.default_rng([int(level), frame])
        return tuple(np.clip(im + rng.normal(0.0, level, im.shape), 0, 255).astype(np.uint8) for im in images)
    if kind == "blur":
        n = int(level)
        k = np.full((1, n), 1.0 / n, np.float32)
        return tuple(cv2.filter2D(im, -1, k, borderType=cv2.BORDER_REPLICATE) for im in images)
    if kind == "brightness":
        return tuple(np.clip(im.astype(np.float32) * level, 0, 255).astype(np.uint8) for im in images)
    if kind == "occlude":
        c = ball_centres(truth[None])[0, 2]  # the blue ball
        out = []
        for im, (uv,) in zip(images, [(p[None],) for p in rig.project(c)]):
            im = im.copy()
            r = 1.3 * rig.camera.fx * 0.025 / c[2]
            cv2.circle(im, (int(round(uv[0, 0])), int(round(uv[0, 1]))), int(np.ceil(r)), (128, 128, 128), -1)
            out.append(im)
        return tuple(out)
    return images


def partial_pose(psi, rig) -> np.ndarray:
    """``psi`` shifted along x_C until the outermost ball's centre is on the right image edge of either camera."""
    out = psi.copy()
    for _ in range(60):
        c = ball_centres(out[None])[0]
        u = max(float(np.max(pp[:, 0])) for pp in rig.project(c))
        target = rig.camera.width - 1.0
        if abs(u - target) < 0.05:
            break
        out[0] += (target - u) * out[2] / rig.camera.fx
    return out


def sequences(scene, kin, kind):
    """Per pose: (frames [(L, R)], truths [ψ], motions [(q_prev, q_dot_prev)]) of the tracking measurement."""
    out = []
    w_T_c0 = kin.w_T_c(Q_E0)
    for psi in POSES:
        if kind == "partial":
            psi = partial_pose(psi, scene.rig)
        w_T_m = w_T_c0 * psi_to_se3(psi)
        if kind == "leave":
            qs, qds = sweep(kin, 120, 0.0, 47.0, DT, period=4.0)
        else:
            qs, qds = sweep(kin, 60, 0.1, 10.0, DT)
        qs = np.concatenate(
            [np.repeat(Q_E0[None], 30, 0), qs] + ([np.repeat(qs[-1:], 30, 0)] if kind == "leave" else [])
        )
        qds = np.concatenate([np.zeros((30, 7)), qds] + ([np.zeros((30, 7))] if kind == "leave" else []))
        frames = [scene.render_world(kin.w_T_c(q), w_T_m) for q in qs]
        truths = [se3_to_psi(kin.w_T_c(q).inverse() * w_T_m) for q in qs]
        out.append((frames, truths, qs, qds, psi))
    return out


def track(rig, kin, seq, kind, level, preset, seed, use_mff):
    frames, truths, qs, qds, _ = seq
    ga, fit = presets.configs(preset, seed=seed)
    rec = Recogniser(rig, ga, fit)
    start_near(rec, truths[0], seed)
    moving = range(30, len(frames))
    pe, fs = [], []
    e = None
    for k, (images, truth) in enumerate(zip(frames, truths)):
        motion = None
        if use_mff and k > 0:
            motion = Motion(kin.w_T_c(qs[k - 1]).rotation, kin.w_J_c(qs[k - 1]), qds[k - 1], DT)
        e = rec.step(*degrade(images, kind, level, truth, rig, k), motion)
        if k in moving:
            pe.append(err(e.psi, truth)[0])
            fs.append(e.fitness)
    d, a = err(e.psi, truths[-1])
    return {"locked": bool(d < POS_TOL and a < ANG_TOL), "error": float(np.median(pe)), "fitness": float(np.mean(fs))}


def track_baseline(rig, seq, kind, level):
    frames, truths, *_ = seq
    base = BaselineRecogniser(rig)
    pe, fs, valid = [], [], []
    e = None
    for k, (images, truth) in enumerate(zip(frames, truths)):
        e = base.step(*degrade(images, kind, level, truth, rig, k))
        if k >= 30:
            pe.append(err(e.psi, truth)[0])
            fs.append(e.fitness)
            valid.append(e.valid)
    d, a = err(e.psi, truths[-1])
    return {
        "locked": bool(d < POS_TOL and a < ANG_TOL and e.valid),
        "error": float(np.median(pe)),
        "fitness": float(np.mean(fs)),
        "valid": float(np.mean(valid)),
    }


def acquire(rig, images, truth, kind, level, preset, seed, frames=100, tail=30):
    ga, fit = presets.configs(preset, seed=seed)
    rec = Recogniser(rig, ga, fit)
    good, pe, fs = [], [], []
    for k in range(frames):
        e = rec.step(*degrade(images, kind, level, truth, rig, k))
        if k >= frames - tail:
            d, a = err(e.psi, truth)
            good.append(d < POS_TOL and a < ANG_TOL)
            pe.append(d)
            fs.append(e.fitness)
    return {"locked": bool(all(good)), "error": float(np.median(pe)), "fitness": float(np.mean(fs))}


def agg(runs: list[dict]) -> dict:
    """Per-seed results -> mean ± std of each metric (the rate is the mean of the per-seed lock fractions)."""
    out = {}
    for key in runs[0]:
        v = np.array([r[key] for r in runs], float)
        out[key] = {"mean": float(v.mean()), "std": float(v.std())}
    return out


def measure(n_poses: int, seeds) -> dict:
    kin = ArmKinematics()
    rows, cache = [], {}
    with MarkerScene() as scene:
        rig = scene.rig
        for label, kind, level in CONDITIONS:
            t0 = time.perf_counter()
            geometry = kind if kind in ("partial", "leave") else "normal"  # image conditions share the renders
            if geometry not in cache:
                cache[geometry] = sequences(scene, kin, geometry)[:n_poses]
            seqs = cache[geometry]
            row = {"condition": label, "kind": kind, "level": level}
            for preset in presets.GA_PRESETS:
                for use_mff in (False, True):
                    per_seed = []
                    for seed in seeds:
                        r = [track(rig, kin, s, kind, level, preset, seed, use_mff) for s in seqs]
                        per_seed.append(
                            {
                                "locked": np.mean([x["locked"] for x in r]),
                                "error": np.mean([x["error"] for x in r]),
                                "fitness": np.mean([x["fitness"] for x in r]),
                            }
                        )
                    row[f"track {preset} mff {'on' if use_mff else 'off'}"] = agg(per_seed)
            b = [track_baseline(rig, s, kind, level) for s in seqs]
            row["track baseline"] = {
                k: {"mean": float(np.mean([x[k] for x in b])), "std": float(np.std([x[k] for x in b]))} for k in b[0]
            }
            if kind != "leave":
                for preset in presets.GA_PRESETS:
                    per_seed = []
                    for seed in seeds:
                        r = [acquire(rig, s[0][0], s[1][0], kind, level, preset, seed) for s in seqs]
                        per_seed.append(
                            {
                                "locked": np.mean([x["locked"] for x in r]),
                                "error": np.mean([x["error"] for x in r]),
                                "fitness": np.mean([x["fitness"] for x in r]),
                            }
                        )
                    row[f"acquire {preset}"] = agg(per_seed)
            rows.append(row)
            print(
                f"  {label:20s} "
                + "  ".join(
                    f"{k.replace('track ', '')}: {v['locked']['mean']:.2f}/{v['error']['mean'] * 1e3:.1f}mm/"
                    f"{v['fitness']['mean']:.2f}"
                    for k, v in row.items()
                    if isinstance(v, dict)
                )
                + f"  ({time.perf_counter() - t0:.0f} s)",
                flush=True,
            )
    return {
        "rows": rows,
        "poses": [p.tolist() for p in POSES[:n_poses]],
        "seeds": list(seeds),
        "tolerance": {"position_m": POS_TOL, "angle_deg": ANG_TOL},
    }


COLUMNS = [
    "track suite mff on",
    "track suite mff off",
    "track paper mff on",
    "track paper mff off",
    "track baseline",
    "acquire suite",
    "acquire paper",
]


def cell(v: dict | None) -> str:
    if v is None:
        return "–"
    lk, e, f = v["locked"], v["error"], v["fitness"]
    return (
        f"{lk['mean'] * 100:.0f}±{lk['std'] * 100:.0f} % · {e['mean'] * 1e3:.1f}±{e['std'] * 1e3:.1f} mm · "
        f"F {f['mean']:.2f}±{f['std']:.2f}"
    )


def table(doc: dict) -> str:
    f = doc["figures"]
    head = "| condition | " + " | ".join(COLUMNS) + " |"
    lines = [
        f"Robustness (`benchmarks/bench_robustness.py`; {len(f['poses'])} poses × {len(f['seeds'])} seeds; each "
        "cell: locked/converged rate · median position error · mean best F, mean ± std over the seeds; the "
        "baseline's ± is over the poses):",
        "",
        head,
        "|" + "---|" * (len(COLUMNS) + 1),
    ]
    for r in f["rows"]:
        lines.append(f"| {r['condition']} | " + " | ".join(cell(r.get(c)) for c in COLUMNS) + " |")
    lines += ["", f"![robustness](../benchmarks/results/{PLOT.name})", "", f"({provenance_line(doc)}.)"]
    return "\n".join(lines)


def plot(doc: dict) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    f = doc["figures"]
    rows = f["rows"]
    metrics = (
        ("locked", "locked / converged rate", 1.0),
        ("error", "median position error [mm]", 1e3),
        ("fitness", "mean best F", 1.0),
    )
    fig, axes = plt.subplots(3, 1, figsize=(11, 9), sharex=True)
    x = np.arange(len(rows))
    width = 0.8 / len(COLUMNS)
    for ax, (key, title, scale) in zip(axes, metrics):
        for i, col in enumerate(COLUMNS):
            m = [r[col][key]["mean"] * scale if col in r else np.nan for r in rows]
            s = [r[col][key]["std"] * scale if col in r else np.nan for r in rows]
            ax.bar(x + (i - len(COLUMNS) / 2 + 0.5) * width, m, width, yerr=s, label=col, capsize=1.5)
        ax.set_ylabel(title)
        if key == "error":
            ax.set_yscale("log")
    axes[-1].set_xticks(x, [r["condition"] for r in rows], rotation=35, ha="right")
    axes[0].legend(fontsize=7, ncol=4, loc="lower left")
    fig.suptitle(provenance_line(doc), fontsize=7)
    fig.tight_layout()
    fig.savefig(PLOT, dpi=90)
    plt.close(fig)


BLOCK = "bench_robustness"  # <!-- bench_robustness:begin --> ... :end -->


def write_docs() -> None:
    doc = read_result(RESULT)
    plot(doc)
    replace_block(README, BLOCK, table(doc), missing="append")
    print(f"wrote the robustness table into {README} and {PLOT}")


def main() -> int:
    ap = measure_cli.parser(__doc__)
    ap.add_argument("--poses", type=int, default=len(POSES), choices=range(1, len(POSES) + 1), help="of POSES")
    a = ap.parse_args()
    if a.write_docs:
        write_docs()
        return 0
    cv2.setNumThreads(1)
    poses = 1 if a.quick else a.poses
    return measure_cli.measure_and_write(RESULT, lambda: measure(poses, range(2 if a.quick else 3)), quick=a.quick)


if __name__ == "__main__":
    sys.exit(main())
