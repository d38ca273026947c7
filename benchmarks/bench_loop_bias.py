"""The estimate's bias in the scene the loop renders (issue #28 item 2): open loop, one change at a time.

    .venv/bin/python benchmarks/bench_loop_bias.py            # -> benchmarks/results/loop_bias_isolate.json
    .venv/bin/python benchmarks/bench_loop_bias.py --quick    # one seed, fewer frames (a smoke run, no JSON)
    .venv/bin/python benchmarks/bench_loop_bias.py --seeds 1 --poses "1.3 m" --variants ideal loop \
        --shift y 0,0.35,0.7,1.05,1.4,1.75,2.1,2.45 --out benchmarks/results/loop_bias_phase.json
    .venv/bin/python benchmarks/bench_loop_bias.py --presets suite --seeds 1 --poses "1.3 m" --variants ideal \
        "ideal, supersampled x3" loop "supersampled x3 (pixel-area integration)" \
        --shift y 0,0.35,0.7,1.05,1.4,1.75,2.1,2.45 --out benchmarks/results/loop_bias_phase_supersampled.json
    .venv/bin/python benchmarks/bench_loop_bias.py --presets paper --variants loop --seeds 40 --frames 150 \
        --tail 100 --rec-set "start_half_width=[0.05,0.05,0.08,0.1,0.1,0.1]" \
        --out benchmarks/results/paper_start_width_x1.json     # (and [0.02,...,0.04] -> paper_start_width_x04.json)
    .venv/bin/vs-run sweep sweeps/paper_still_0.9m.yaml --jobs 2 --out DIR   # and paper_still_1.3m, per configuration
    .venv/bin/python benchmarks/bench_loop_bias.py --still LABEL=DIR ...    # -> benchmarks/results/paper_still.json
    .venv/bin/vs-run sweep sweeps/loop_bias_0.9m.yaml --jobs 2
    .venv/bin/vs-run sweep sweeps/loop_bias_1.3m.yaml --jobs 2
    .venv/bin/python benchmarks/bench_loop_bias.py --closed-loop   # the two sweeps -> benchmarks/results/loop_bias.json

``bench_bias`` renders a MarkerScene (the marker alone, no arm, no floor) and finds no bias worth a millimetre;
the closed loop's still-camera runs hold the hand about a pixel off vertically. This script renders the pairs the
way vs-sim renders them in the loop (``vs_sim.core.Simulator`` with the parameters vs-run gives it for the
scenario, the arm holding still at its start pose, the marker placed so that the camera sees it at the goal) and
runs the recogniser core on them (its camera model from the CameraInfo pair, as the node builds it), its first
population round the truth. Per frame: the estimate minus the truth ᶜψ_M (the frame's ground truth); per run the
mean over the last ``--tail`` frames. Each variant changes one thing from the loop's scene (``VARIANTS``).

``--closed-loop`` gathers the closed loop's figure from the two sweeps (the hand starts at the goal, a still
target, both presets): the true hand error's mean over the steady window (``hand_error.mean_steady``, Σ_E0) per
axis over the seeds, against the goal |mean| <= 1.0 mm per axis.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from builtin_interfaces.msg import Time

from vs_analysis.metrics import near_mask, near_truth
from vs_analysis.runs import figure_at
from vs_analysis.statistics import stat
from vs_bringup import scenario as sc
from vs_interfaces.conversions import camera_infos_to_rig, stereo_camera_infos
from vs_interfaces.provenance import LoadSampler, write_result
from vs_interfaces.se3 import psi_to_se3, se3_to_psi
from vs_recognition import settings as rec_node_settings
from vs_recognition.recogniser import Recogniser
from vs_sim import settings as sim_node_settings
from vs_sim.camera import Lighting
from vs_sim.core import Simulator
from vs_sim.params import REALISTIC

HERE = Path(__file__).resolve().parent
RESULT = HERE / "results" / "loop_bias_isolate.json"
CLOSED_RESULT = HERE / "results" / "loop_bias.json"
STILL_RESULT = HERE / "results" / "paper_still.json"
#: the paper preset's still-camera sweeps (issue #28 item 2): pose -> sweeps/NAME.yaml
STILL_SWEEPS = {"0.9 m": "paper_still_0.9m", "1.3 m": "paper_still_1.3m"}
STILL_RMS_MM = 5.0  #: the hand within 5 mm (RMS x, y, z) of where it started
STILL_NEAR = 0.98  #: after acquisition, this share of frames with an estimate near the truth
SWEEPS = {"0.9 m": "loop_bias_0.9m", "1.3 m": "loop_bias_1.3m"}  # sweeps/NAME.yaml, run into runs/sweeps/NAME/
CLOSED_AXES = ("x", "y", "z")
CLOSED_BOUND_MM = 1.0  #: mean true hand error per axis (issue #28 item 2)
AXES = ("x_mm", "y_mm", "z_mm", "eps1", "eps2", "eps3")
SCALE = np.array([1e3, 1e3, 1e3, 1.0, 1.0, 1.0])
#: the goal poses of the loop's still-target conditions: E1/E3's goal (0.9 m) and E2's start pose (1.3 m)
POSES: dict[str, tuple[str, list[float]]] = {
    "0.9 m": ("e1_step", [0.0, 0.010, 0.900, 0.0, 0.0, 0.0]),
    "1.3 m": ("e2_dynamic", [0.0, 0.070, 1.300, 0.0, 0.0, 0.0]),
}
PRESETS = ("suite", "paper")
#: variant -> vs-sim parameters over the loop's (the preset's realistic cameras): one change each; "ideal" turns
#: every realistic effect off, and "ideal + X" turns one back on; ``_no_crop``: the renderer's crop off;
#: ``_flat_light``: ambient light only
VARIANTS: dict[str, dict[str, Any]] = {
    "loop": {},
    "no crop (whole image drawn)": {"_no_crop": True},
    "flat light (ambient only)": {"_flat_light": True},
    "supersampled x3 (pixel-area integration)": {"_supersample": 3},
    "ideal, supersampled x3": {"realistic": False, "_supersample": 3},
    "floor tiled (no crop)": {"render_floor": "tiled"},
    "no rods": {"render_rods": False},
    "no gravity": {"gravity": False},
    "ideal": {"realistic": False},
    **{f"ideal + {k}": {"realistic": False, k: list(v) if isinstance(v, tuple) else v} for k, v in REALISTIC.items()},
}


def run_variant(
    preset: str, pose: str, variant: str, seeds: list[int], frames: int, tail: int, rec_sets: dict | None = None
) -> dict[str, Any]:
    scenario, psi = POSES[pose]
    s = sc.load(scenario, preset=preset)
    s["start_c_psi_m"] = list(psi)
    changes = {k: v for k, v in VARIANTS[variant].items() if not k.startswith("_")}
    sim_settings = sim_node_settings.build({**sc.node_params(s, "sim"), **changes})
    rec_values = {**sc.node_params(s, "recognition"), **(rec_sets or {})}
    out: dict[str, Any] = {"preset": preset, "pose": pose, "variant": variant, "sim_params": VARIANTS[variant],
                           "recognition_params": dict(rec_sets or {})}  # fmt: skip
    per_seed = []
    sim = Simulator(sim_settings.config)
    if VARIANTS[variant].get("_no_crop"):
        sim.stereo.bounds = None  # TinyRenderer draws each whole image, not the rectangle round marker and arm
    if VARIANTS[variant].get("_supersample"):
        sim.stereo.supersample = int(VARIANTS[variant]["_supersample"])
    if VARIANTS[variant].get("_flat_light"):
        sim.stereo.lighting = Lighting(ambient=1.0, diffuse=0.0)  # no shading across a ball
    try:
        for seed in seeds:
            sim.reset()
            sim.set_marker_pose(sim_settings.w_T_m)
            frame = sim.render_frame()
            rig = camera_infos_to_rig(*stereo_camera_infos(sim.rig, Time(), "left", "right"))
            truth0 = se3_to_psi(frame.c_T_m)
            settings = rec_node_settings.build(
                {**rec_values, "initial_population": "start", "start_c_psi_m": truth0.round(6).tolist(), "seed": seed}
            )
            rec = Recogniser(rig, settings.ga, settings.fitness, settings.valid_threshold)
            errs, offsets, fits, valid, seen, truth = [], [], [], [], [], []
            for k in range(frames):
                if k:
                    sim.advance_to_next_frame()
                    frame = sim.render_frame()
                e = rec.step(frame.left, frame.right)
                seen.append(np.asarray(e.psi, float))
                truth.append(se3_to_psi(frame.c_T_m))
                if k >= frames - tail:
                    errs.append((seen[-1] - truth[-1]) * SCALE)
                    # where a loop that nulls this estimate's error leaves the camera: ᶜᵈT_C = ᶜT̂_M ᶜT_M⁻¹
                    offsets.append(se3_to_psi(psi_to_se3(e.psi) * frame.c_T_m.inverse()) * SCALE)
                    fits.append(e.fitness)
                    valid.append(e.valid)
            errs_a = np.array(errs)
            near = near_mask(np.array(seen[-tail:]), np.array(truth[-tail:]))  # over the tail
            per_seed.append(
                {
                    "seed": seed,
                    "mean": dict(zip(AXES, errs_a.mean(axis=0).round(5).tolist())),
                    "hand_offset_mean": dict(zip(AXES, np.mean(offsets, axis=0).round(5).tolist())),
                    "std_over_frames": dict(zip(AXES, errs_a.std(axis=0).round(5).tolist())),
                    "fitness_mean": round(float(np.mean(fits)), 4),
                    "valid_fraction": round(float(np.mean(valid)), 4),
                    "near_fraction": round(float(np.mean(near)), 4),
                    # over every frame: the first near one (acquisition) and the share near from it on
                    "near_all_frames": near_truth(
                        np.arange(frames) / sim.config.camera_fps, np.array(seen), np.array(truth)
                    ),
                    "truth_c_psi_m": truth0.round(6).tolist(),
                }
            )
    finally:
        sim.close()
    means = np.array([[r["mean"][a] for a in AXES] for r in per_seed])
    offs = np.array([[r["hand_offset_mean"][a] for a in AXES] for r in per_seed])
    out["per_seed"] = per_seed
    out["hand_offset_mean_over_seeds"] = dict(zip(AXES, offs.mean(axis=0).round(5).tolist()))
    out["mean_over_seeds"] = dict(zip(AXES, means.mean(axis=0).round(5).tolist()))
    spread = means.std(axis=0, ddof=1) if len(means) > 1 else np.zeros(len(AXES))
    out["std_over_seeds"] = dict(zip(AXES, spread.round(5).tolist()))
    return out


def shifted_poses(poses: list[str], axis: str, shifts_mm: list[float]) -> list[str]:
    """Add to ``POSES`` each pose moved along ``axis`` (x, y or z of Σ_C) by each shift [mm]; their names, in order.
    A still image's edges fall on the pixel grid at one phase: shifts of a fraction of a pixel show how much of an
    offset is that phase's (it changes with the shift) and how much the model's (it stays)."""
    i = "xyz".index(axis)
    names = []
    for pose in poses:
        scenario, psi = POSES[pose]
        for d in shifts_mm:
            moved = list(psi)
            moved[i] += d * 1e-3
            name = f"{pose} {axis}{d:+.2f} mm"
            POSES[name] = (scenario, moved)
            names.append(name)
    return names


def closed_loop(sweeps_dir: Path) -> dict[str, Any]:
    """The two sweeps' runs per preset and pose: hand_error.mean_steady per axis over the seeds, and the goal."""
    rows, commits = [], set()
    for pose, name in SWEEPS.items():
        doc = json.loads((sweeps_dir / name / "sweep.json").read_text())
        commits.add(doc["expected_commit"])
        by: dict[str, list[dict]] = {}
        for r in doc["runs"]:
            if not r.get("failure"):
                by.setdefault(r["axes"]["preset"], []).append(r)
        for preset, runs in by.items():
            row: dict[str, Any] = {"pose": pose, "preset": preset, "seeds": sorted(r["seed"] for r in runs)}
            for ax in (*CLOSED_AXES, "eps1", "eps2", "eps3"):
                row[ax] = stat([(r.get("hand_error") or {}).get("mean_steady", {}).get(ax) for r in runs], 4)
            row["invalid_fraction"] = stat([(r.get("estimates") or {}).get("invalid_fraction") for r in runs], 4)
            row["fitness_mean"] = stat([r.get("fitness_mean") for r in runs], 4)
            row["within_bound"] = all(
                row[ax]["mean"] is not None and abs(row[ax]["mean"]) <= CLOSED_BOUND_MM for ax in CLOSED_AXES
            )
            rows.append(row)
    return {"sweeps": SWEEPS, "sweep_commits": sorted(commits), "bound_mm": CLOSED_BOUND_MM, "rows": rows}


def still_camera(labelled: list[tuple[str, Path]]) -> dict[str, Any]:
    """The paper preset's still-camera sweeps (``STILL_SWEEPS``), one directory per configuration (``label``: what
    it changes): per pose the hand's RMS x, y, z, the estimates near the truth after acquisition, the runs that
    never acquired, F̄ (whole run and steady window), over the seeds; each run against the goals."""
    rows = []
    for label, root in labelled:
        for pose, name in STILL_SWEEPS.items():
            path = root / name / "sweep.json"
            if not path.exists():
                continue
            doc = json.loads(path.read_text())
            runs = [r for r in doc["runs"] if not r.get("failure")]
            row: dict[str, Any] = {"label": label, "pose": pose, "commit": doc["expected_commit"],
                                   "seeds": [r["seed"] for r in runs]}  # fmt: skip
            for ax in CLOSED_AXES:
                row[f"rms_{ax}_mm"] = stat([figure_at(r, f"hand_error.rms_whole.{ax}") for r in runs], 3)
            after = [figure_at(r, "recognition.near.fraction_after_acquisition") for r in runs]
            row["near_after_acquisition"] = stat(after, 4)
            row["acquired_s"] = stat([figure_at(r, "recognition.near.acquired_s") for r in runs], 3)
            row["fitness_mean"] = stat([r.get("fitness_mean") for r in runs], 4)
            row["fitness_mean_steady"] = stat([r.get("fitness_mean_steady") for r in runs], 4)
            row["invalid_fraction"] = stat([figure_at(r, "estimates.invalid_fraction") for r in runs], 4)
            row["runs_within_goals"] = sum(
                all((figure_at(r, f"hand_error.rms_whole.{ax}") or np.inf) <= STILL_RMS_MM for ax in CLOSED_AXES)
                and (a or 0.0) >= STILL_NEAR
                for r, a in zip(runs, after)
            )
            rows.append(row)
    return {"sweeps": STILL_SWEEPS, "rms_bound_mm": STILL_RMS_MM, "near_bound": STILL_NEAR, "rows": rows}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--frames", type=int, default=90, help="generations (one per rendered frame) per run")
    ap.add_argument("--tail", type=int, default=45, help="the last frames averaged")
    ap.add_argument("--presets", nargs="*", default=list(PRESETS))
    ap.add_argument("--poses", nargs="*", default=list(POSES))
    ap.add_argument("--variants", nargs="*", default=list(VARIANTS))
    ap.add_argument("--quick", action="store_true", help="1 seed, 30 frames, no JSON")
    ap.add_argument("--rec-set", action="append", default=[], metavar="KEY=VALUE",
                    help="a vs-recognition parameter over the preset's (YAML value), for every run")  # fmt: skip
    ap.add_argument("--no-json", action="store_true", help="print only")
    ap.add_argument("--out", default=str(RESULT))
    ap.add_argument("--closed-loop", action="store_true", help="gather the two loop_bias sweeps instead")
    ap.add_argument("--shift", nargs=2, metavar=("AXIS", "MM,MM,..."), default=None,
                    help="each pose moved along x|y|z of Σ_C by these millimetres (sub-pixel phases)")  # fmt: skip
    ap.add_argument("--sweeps-dir", type=Path, default=HERE.parent / "runs" / "sweeps")
    ap.add_argument("--still", nargs="+", metavar="LABEL=DIR", default=None,
                    help="gather the paper_still sweeps under each DIR (one configuration each)")  # fmt: skip
    a = ap.parse_args()
    if a.still:
        labelled = [(kv.split("=", 1)[0], Path(kv.split("=", 1)[1])) for kv in a.still]
        with LoadSampler() as load:
            figures = still_camera(labelled)
        for r in figures["rows"]:
            rms = "  ".join(f"{ax} {r[f'rms_{ax}_mm']['mean']:.2f}" for ax in CLOSED_AXES)
            print(f"{r['label']:28s} {r['pose']:6s} RMS {rms} mm  near after acq {r['near_after_acquisition']['mean']} "
                  f"(never acquired {r['near_after_acquisition']['missing']})  F {r['fitness_mean']['mean']}  "
                  f"within goals {r['runs_within_goals']}/{len(r['seeds'])}")  # fmt: skip
        write_result(STILL_RESULT, figures, load=load, command=sys.argv)
        print(f"wrote {STILL_RESULT}")
        return 0
    if a.closed_loop:
        with LoadSampler() as load:
            figures = closed_loop(a.sweeps_dir)
        for r in figures["rows"]:
            cells = "  ".join(f"{ax} {r[ax]['mean']:+.3f} ± {r[ax]['std'] or 0:.3f}" for ax in CLOSED_AXES)
            print(f"{r['preset']:6s} {r['pose']:6s} {cells} mm  within {CLOSED_BOUND_MM} mm: {r['within_bound']}")
        write_result(CLOSED_RESULT, figures, load=load, command=sys.argv)
        print(f"wrote {CLOSED_RESULT}")
        return 0
    if a.shift:
        a.poses = shifted_poses(a.poses, a.shift[0], [float(v) for v in a.shift[1].split(",")])
    rec_sets = {k: yaml.safe_load(v) for k, v in (kv.split("=", 1) for kv in a.rec_set)}
    seeds = [1] if a.quick else list(range(1, a.seeds + 1))
    frames, tail = (30, 15) if a.quick else (a.frames, a.tail)
    rows = []
    with LoadSampler() as load:
        for preset in a.presets:
            for pose in a.poses:
                for variant in a.variants:
                    r = run_variant(preset, pose, variant, seeds, frames, tail, rec_sets)
                    m, h = r["mean_over_seeds"], r["hand_offset_mean_over_seeds"]
                    print(
                        f"{preset:6s} {pose:6s} {variant:34s} x {m['x_mm']:+7.3f} y {m['y_mm']:+7.3f} "
                        f"z {m['z_mm']:+7.3f} mm  eps1 {m['eps1']:+.5f}  F {r['per_seed'][0]['fitness_mean']:.3f} "
                        f"near {min(x['near_fraction'] for x in r['per_seed']):.2f} "
                        f"acquired {sum(x['near_all_frames']['acquired_s'] is not None for x in r['per_seed'])}"
                        f"/{len(r['per_seed'])} | hand offset x {h['x_mm']:+6.2f} "
                        f"y {h['y_mm']:+6.2f} z {h['z_mm']:+6.2f} mm",
                        flush=True,
                    )
                    rows.append(r)
    if a.quick or a.no_json:
        return 0
    figures = {
        "rec_sets": rec_sets,
        "seeds": seeds,
        "frames": frames,
        "tail": tail,
        "poses": POSES,
        "variants": VARIANTS,
        "rows": rows,
    }
    write_result(a.out, figures, load=load, command=sys.argv)
    print(f"wrote {a.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
