"""Bias of the still-camera estimate: the MEAN error (not only the median of |error|) per axis, at every pose of a
grid over the working range, over seeds, with and without MFF, for both GA presets.

    .venv/bin/python benchmarks/bench_bias.py                 # the grid, 3 seeds -> benchmarks/results/bench_bias.json
    .venv/bin/python benchmarks/bench_bias.py --write-docs    # the README table from the JSON (no measuring)
    .venv/bin/python benchmarks/bench_bias.py --quick         # 2 depths, 2 seeds (a smoke run, no JSON)
    .venv/bin/python benchmarks/bench_bias.py --isolate       # the fitness's own optimum per variant (no GA)
    .venv/bin/python benchmarks/bench_bias.py --cost          # CPU per generation: default vs the first pattern

Grid: depths 0.8, 1.1, 1.4 m on the optical axis x 5 orientations (none; 25 deg about x_C, both signs;
25 deg about y_C, both signs). Each run: the GA from a random population on the still rendered pair for
``--frames`` frames; the estimate of the last ``--tail`` frames is averaged. A run counts as converged when its
tail stays within 10 mm / 2 deg and valid; the per-pose mean is taken over the converged runs' tail frames (all
seeds pooled). Start: "near" -- the population uniform in a box around the truth (±30 mm x, y, ±50 mm z,
±0.05 ε), so the GA tracks (both presets; the plain paper GA rarely finds the marker from a random population,
see the robustness sweeps); "random" (``--with-random``) -- the suite's GA from a random population.
MFF "on": every frame is fed forward with the measured motion of a still arm (q_dot = 0, the
node's path with frame joint states present) -- by Eq. (3) a zero shift, so "on" must equal "off": it is run for
the first seed and compared frame by frame with "off" (``identical_to_mff_off_seed0``).
Bounds (issue #13): |mean| <= 0.5 mm in x and y, <= 1.0 mm in z, <= 0.001 in each eps.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np
import pinocchio as pin

from vs_interfaces.kinematics import Q_E0, ArmKinematics
from vs_interfaces.provenance import LoadSampler, provenance_line, read_result, replace_block, write_result
from vs_interfaces.se3 import psi_to_se3, se3_to_psi
from vs_recognition import presets
from vs_recognition.mff import Motion
from vs_recognition.recogniser import Recogniser
from vs_sim.scene import MarkerScene

HERE = Path(__file__).resolve().parent
RESULT = HERE / "results" / "bench_bias.json"
README = HERE.parent / "vs_recognition" / "README.md"
BOUNDS = {"x": 0.5e-3, "y": 0.5e-3, "z": 1.0e-3, "e1": 1e-3, "e2": 1e-3, "e3": 1e-3}
AXES = list(BOUNDS)
POS_TOL, ANG_TOL = 0.010, 2.0
TILTS = (("none", None, 0.0), ("+25 x", 0, 25.0), ("-25 x", 0, -25.0), ("+25 y", 1, 25.0), ("-25 y", 1, -25.0))


#: (preset, start) measured; ("suite", "random") -- the suite's GA from a random population -- is left out of the
#: default run to fit the shared machine (``--with-random`` adds it).
CONFIGS: list[tuple[str, str]] = [("suite", "near"), ("paper", "near")]


def grid(depths) -> list[dict]:
    out = []
    for z in depths:
        for name, axis, deg in TILTS:
            w = np.zeros(3)
            if axis is not None:
                w[axis] = np.radians(deg)
            psi = se3_to_psi(pin.SE3(pin.exp3(w), np.array([0.0, 0.0, z])))
            out.append({"z": float(z), "tilt": name, "psi": psi})
    return out


NEAR = np.array([0.03, 0.03, 0.05, 0.05, 0.05, 0.05])  #: half-widths of the "near" start box around the truth


def start_near(rec: Recogniser, psi_true: np.ndarray, seed: int) -> None:
    """Replace the random population by one uniform in a box around the truth (±30 mm in x, y, ±50 mm in z,
    ±0.05 in ε): the GA then tracks the target, as in a servo run after the search; the estimate's bias is
    the bias of what it tracks, without the search problem (which the robustness sweeps measure)."""
    rng = np.random.default_rng([seed, 7])
    n = rec.ga.config.population
    rec.ga.population = rec.ga.constrain(psi_true + rng.uniform(-1.0, 1.0, (n, 6)) * NEAR)


def run(rig, images, psi_true, preset, seed, use_mff, frames, tail, still_motion, start="near"):
    ga, fit = presets.configs(preset, seed=seed)
    rec = Recogniser(rig, ga, fit)
    if start == "near":
        start_near(rec, psi_true, seed)
    errs, good, fits = [], [], []
    for k in range(frames):
        e = rec.step(*images, still_motion if use_mff else None)
        if k >= frames - tail:
            d = e.psi - psi_true
            ang = np.degrees(np.linalg.norm(pin.log3(psi_to_se3(psi_true).rotation.T @ psi_to_se3(e.psi).rotation)))
            errs.append(d)
            fits.append(e.fitness)
            good.append(bool(np.linalg.norm(d[:3]) < POS_TOL and ang < ANG_TOL and e.valid))
    return np.array(errs), all(good), float(np.mean(fits))


def measure(depths, seeds, frames, tail) -> dict:
    kin = ArmKinematics()
    still = Motion(kin.w_T_c(Q_E0).rotation, kin.w_J_c(Q_E0), np.zeros(7), 1.0 / 30.0)
    rows = []
    with MarkerScene() as scene:
        for pose in grid(depths):
            images = scene.render(psi_to_se3(pose["psi"]))
            for preset, start in CONFIGS:
                off_seed0 = None
                for use_mff in (False, True):
                    errs, conv, fits = [], 0, []
                    for seed in seeds if not use_mff else seeds[:1]:  # on: seed 0, compared with off
                        e, ok, f = run(
                            scene.rig, images, pose["psi"], preset, seed, use_mff, frames, tail, still, start
                        )
                        if seed == seeds[0]:
                            if not use_mff:
                                off_seed0 = e
                            else:
                                identical = bool(np.array_equal(e, off_seed0))
                        if ok:
                            errs.append(e)
                            conv += 1
                            fits.append(f)
                    row = {
                        "z": pose["z"],
                        "tilt": pose["tilt"],
                        "psi": pose["psi"].tolist(),
                        "preset": preset,
                        "start": start,
                        "mff": use_mff,
                        "converged": conv,
                        "runs": len(seeds) if not use_mff else 1,
                    }
                    if use_mff:
                        row["identical_to_mff_off_seed0"] = identical
                    if errs:
                        allerr = np.concatenate(errs)
                        seed_means = np.array([x.mean(axis=0) for x in errs])
                        row["mean"] = dict(zip(AXES, allerr.mean(axis=0).tolist()))
                        row["std_of_seed_means"] = dict(zip(AXES, seed_means.std(axis=0).tolist()))
                        row["median_abs"] = dict(zip(AXES, np.median(np.abs(allerr), axis=0).tolist()))
                        row["fitness_mean"] = float(np.mean(fits))
                        row["within_bounds"] = bool(all(abs(row["mean"][a]) <= BOUNDS[a] for a in AXES))
                    else:
                        row["within_bounds"] = False
                    rows.append(row)
                    print(
                        f"  z {pose['z']:.1f} {pose['tilt']:6s} {preset:5s} {start:6s} "
                        f"MFF {'on ' if use_mff else 'off'}: "
                        f"converged {conv}/{row['runs']}"
                        + (
                            "  mean "
                            + " ".join(f"{a} {row['mean'][a] * (1e3 if a in 'xyz' else 1):+.4f}" for a in AXES)
                            + f"  {'ok' if row['within_bounds'] else 'OUT'}"
                            if "mean" in row
                            else ""
                        ),
                        flush=True,
                    )
    passed = {
        f"{p} ({st} start)": all(
            r["within_bounds"] for r in rows if r["preset"] == p and r["start"] == st and not r["mff"]
        )
        for p, st in CONFIGS
    }
    return {
        "rows": rows,
        "bounds": BOUNDS,
        "depths": list(depths),
        "tilts": [t[0] for t in TILTS],
        "seeds": list(seeds),
        "frames": frames,
        "tail": tail,
        "passed": passed,
        "mff_on_equals_off": all(r["identical_to_mff_off_seed0"] for r in rows if r["mff"]),
    }


def table(doc: dict) -> str:
    f = doc["figures"]
    lines = [
        f"Bias of the still-camera estimate (`benchmarks/bench_bias.py`, {len(f['seeds'])} seeds, GA from the "
        f"start in the 'start' column, mean over the converged runs' last {f['tail']} of {f['frames']} frames "
        f"(seed std: the "
        f"scatter of the per-seed means); x, y, z "
        f"in mm, ε ×1000; bounds |x|, |y| ≤ 0.5 mm, |z| ≤ 1.0 mm, |ε| ≤ 1). MFF on (q̇ = 0) identical to MFF off, "
        f"frame by frame, at every pose: {'yes' if f['mff_on_equals_off'] else 'NO'}, so only MFF off is shown. "
        f"Passed: " + ", ".join(f"{p} {'yes' if ok else 'no'}" for p, ok in f["passed"].items()) + ".",
        "",
        "| z [m] | tilt | preset | start | converged | mean x | mean y | mean z | mean ε1 | mean ε2 | mean ε3 | "
        "seed std z / max ε | in bounds |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in f["rows"]:
        if r["mff"]:
            continue
        if "mean" in r:
            m, sd = r["mean"], r["std_of_seed_means"]
            vals = " | ".join(f"{m[a] * 1e3:+.2f}" for a in AXES)
            vals += f" | {sd['z'] * 1e3:.2f} / {max(sd[a] for a in AXES[3:]) * 1e3:.2f}"
        else:
            vals = " | ".join("–" for _ in range(len(AXES) + 1))
        lines.append(
            f"| {r['z']:.1f} | {r['tilt']} | {r['preset']} | {r['start']} | {r['converged']}/{r['runs']} | {vals} | "
            f"{'yes' if r['within_bounds'] else '**no**'} |"
        )
    lines.append("")
    lines.append(f"({provenance_line(doc)}.)")
    return "\n".join(lines)


# --- isolating experiment: where is the fitness's own optimum? ----------------------------------------------
ISOLATE_RESULT = HERE / "results" / "bench_bias_isolate.json"
COST_RESULT = HERE / "results" / "bench_bias_cost.json"
#: the first default of the sample pattern (32 + 32 points over 0.4-0.95 / 1.05-1.35, no self-occlusion)
OLD_PATTERN = dict(samples_inner=32, samples_outer=32, inner_radii=(0.4, 0.95), outer_radii=(1.05, 1.35))
SEARCH_SIGMAS = (2.0, 1.0, 0.5, 0.5, 0.25, 0.25, 0.1, 0.1, 0.05)  #: local search steps [mm, and ε / 1000]


def optimum_offsets(F, images, psi) -> np.ndarray:
    """The offset from the truth of the fitness's own joint optimum near the truth, free of the GA: a local
    random search from the truth (per step 5 rounds of 400 Gaussian candidates about the best so far, the
    step shrinking from 2 to 0.05 mm / 0.002 to 0.00005 in ε; fixed seed). A non-zero offset is the
    fitness's own bias (the GA, given time, finds the same top: the GA table's means are of this size)."""
    rng = np.random.default_rng(1)
    best, f_best = psi.copy(), F(psi[None], *images)[0]
    for sigma in SEARCH_SIGMAS:
        for _ in range(5):
            cand = best + rng.normal(size=(400, 6)) * 1e-3 * sigma
            f = F(cand, *images)
            j = int(f.argmax())
            if f[j] > f_best:
                best, f_best = cand[j], f[j]
    return best - psi


def isolate(depths) -> dict:
    """Variants that each remove or restore one suspected cause: the sample pattern (the first default's 32 +
    32 points over 0.4-0.95 / 1.05-1.35 vs the rim pattern of 128 + 128 over 0.8-0.98 / 1.02-1.2, and 64 +
    64 / 256 + 256 of each), the model's self-occlusion (a nearer ball hides part of another; ``balls_rods``,
    the default: the rods too, by an exact ray test), the marker's grey rods in the images (none, or one
    ball's rod only, against a model of the balls only), the reading of the score maps (bilinear vs nearest
    pixel) and the silhouette model (ellipse vs the r/z circle)."""
    from vs_recognition.fitness import Fitness, FitnessConfig

    blind = dict(self_occlusion="none")
    balls = dict(self_occlusion="balls")
    variants = [
        ("rim 128+128, balls and rods in the model (balls_rods, the default)", True, {}),
        ("rim 128+128, balls only in the model (the previous default)", True, balls),
        ("rim 128+128, no self-occlusion", True, blind),
        ("rim 128+128, balls only, images without rods", False, balls),
        ("rim 128+128, balls only, images with red's rod only", ("red",), balls),
        ("rim 128+128, balls only, images with green's rod only", ("green",), balls),
        ("rim 128+128, balls only, images with blue's rod only", ("blue",), balls),
        ("rim 128+128, balls and rods, nearest pixel", True, dict(interpolation="nearest")),
        ("rim 128+128, balls and rods, circle", True, dict(silhouette="circle")),
        ("rim 64+64, balls and rods", True, dict(samples_inner=64, samples_outer=64)),
        ("first pattern 32+32, no self-occlusion (the first default)", True, dict(OLD_PATTERN, **blind)),
        ("first pattern 32+32, balls and rods", True, OLD_PATTERN),
        ("first pattern 256+256, balls and rods", True, dict(OLD_PATTERN, samples_inner=256, samples_outer=256)),
    ]
    poses = grid(depths)
    shots = {}
    for rods in dict.fromkeys(v[1] for v in variants):  # the images of each marker variant (rods drawn)
        with MarkerScene(rods=rods) as scene:
            rig = scene.rig
            shots[rods] = [scene.render(psi_to_se3(p["psi"])) for p in poses]
    rows = []
    for name, rods, fit_kw in variants:
        F = Fitness(rig, FitnessConfig(**fit_kw))
        offs = np.array([optimum_offsets(F, im, p["psi"]) for p, im in zip(poses, shots[rods])])
        row = {
            "variant": name,
            "fitness": fit_kw,
            "image_rods": list(rods) if isinstance(rods, tuple) else rods,
            "mean_offset": dict(zip(AXES, offs.mean(axis=0).tolist())),
            "max_abs_offset": dict(zip(AXES, np.abs(offs).max(axis=0).tolist())),
            "poses_within_bounds": int(sum(all(abs(o[j]) <= BOUNDS[a] for j, a in enumerate(AXES)) for o in offs)),
            "poses": len(offs),
            "offsets": offs.tolist(),
        }
        rows.append(row)
        print(
            f"  {name:66s} max|.| "
            + " ".join(f"{a} {row['max_abs_offset'][a] * 1e3:.2f}" for a in AXES)
            + f"  in bounds {row['poses_within_bounds']}/{row['poses']}",
            flush=True,
        )
    return {
        "rows": rows,
        "depths": list(depths),
        "tilts": [t[0] for t in TILTS],
        "search_sigmas": list(SEARCH_SIGMAS),
        "bounds": BOUNDS,
    }


#: the fitness variants the cost is measured for, against the default (the first)
COST_VARIANTS = (
    ("default (rim 128+128, balls and rods)", {}),
    ("balls only (rim 128+128)", dict(self_occlusion="balls")),
    ("first pattern (32+32, none)", dict(OLD_PATTERN, self_occlusion="none")),
)


def cost(pairs: int = 10, block: int = 20) -> dict:
    """CPU time of one ``Recogniser.step`` (one generation: GA operators + fitness of the population) with
    each of ``COST_VARIANTS``, population 100 and 400, tracking at 1.1 m on a still pair: the variants in
    turn, ``block`` generations each, ``pairs`` times; the ratio of the default to each is taken round by
    round (process CPU time, so the other processes' load shows less)."""
    from dataclasses import replace

    out = []
    with MarkerScene() as scene:
        pose = grid((1.1,))[0]
        images = scene.render(psi_to_se3(pose["psi"]))
        for population in (100, 400):
            recs = []
            for _, kw in COST_VARIANTS:
                ga, fit = presets.configs("suite", seed=0, population=population)
                rec = Recogniser(scene.rig, ga, replace(fit, **kw))
                start_near(rec, pose["psi"], 0)
                for _ in range(10):
                    rec.step(*images)
                recs.append(rec)
            ms: list[list[float]] = [[] for _ in recs]
            for _ in range(pairs):
                for rec, t in zip(recs, ms):
                    t0 = time.process_time()
                    for _ in range(block):
                        rec.step(*images)
                    t.append((time.process_time() - t0) / block * 1e3)
            a = np.array(ms[0])
            row = {"population": population, "variants": []}
            for (name, kw), t in zip(COST_VARIANTS, ms):
                ratio = a / np.array(t)
                row["variants"].append(
                    {
                        "variant": name,
                        "fitness": kw,
                        "ms": float(np.median(t)),
                        "default_over_this": {
                            "median": float(np.median(ratio)),
                            "min": float(ratio.min()),
                            "max": float(ratio.max()),
                        },
                    }
                )
            out.append(row)
            print(f"  population {population}: {row}", flush=True)
    return {"rows": out, "pairs": pairs, "block": block}


def isolate_table(doc: dict) -> str:
    f = doc["figures"]
    lines = [
        "Isolating experiment (`benchmarks/bench_bias.py --isolate`): the offset of the fitness's own joint "
        "optimum from the truth (a local search from the truth, no GA) over the same grid, one variant of the "
        "model or the images at a time; mean and max |offset| over the poses (x, y, z in mm, ε ×1000), and the "
        "poses whose offsets are all within the bounds:",
        "",
        "| variant | mean x / y / z | mean ε1 / ε2 / ε3 | max abs x / y / z | max abs ε1 / ε2 / ε3 | in bounds |",
        "|---|---|---|---|---|---|",
    ]
    for r in f["rows"]:
        m, x = r["mean_offset"], r["max_abs_offset"]
        lines.append(
            f"| {r['variant']} | "
            + " / ".join(f"{m[a] * 1e3:+.2f}" for a in AXES[:3])
            + " | "
            + " / ".join(f"{m[a] * 1e3:+.2f}" for a in AXES[3:])
            + " | "
            + " / ".join(f"{x[a] * 1e3:.2f}" for a in AXES[:3])
            + " | "
            + " / ".join(f"{x[a] * 1e3:.2f}" for a in AXES[3:])
            + f" | {r['poses_within_bounds']}/"
            f"{r['poses']} |"
        )
    lines += ["", f"({provenance_line(doc)}.)"]
    return "\n".join(lines)


def cost_table(doc: dict) -> str:
    f = doc["figures"]
    names = [v["variant"] for v in f["rows"][0]["variants"]]
    lines = [
        f"Cost of the fitness (`benchmarks/bench_bias.py --cost`): CPU time of one generation (GA + fitness of the "
        f"population) on a still pair at 1.1 m for each fitness variant, in turn {f['pairs']} times {f['block']} "
        f"generations; the ratio of the default to each is taken round by round (median, min-max). Compare the "
        f"ratios, not the milliseconds, when the machine was loaded (the provenance line).",
        "",
        "| population | "
        + " | ".join(f"{n} [ms]" for n in names)
        + " | "
        + " | ".join(f"default / {n}" for n in names[1:])
        + " |",
        "|---|" + "---|" * (2 * len(names) - 1),
    ]
    for r in f["rows"]:
        ms = " | ".join(f"{v['ms']:.2f}" for v in r["variants"])
        ratio = [v["default_over_this"] for v in r["variants"][1:]]
        ratios = " | ".join(f"{q['median']:.2f} ({q['min']:.2f}-{q['max']:.2f})" for q in ratio)
        lines.append(f"| {r['population']} | {ms} | {ratios} |")
    lines += ["", f"({provenance_line(doc)}.)"]
    return "\n".join(lines)


BLOCK = "bench_bias"  # <!-- bench_bias:begin --> ... :end -->


def write_docs() -> None:
    doc = read_result(RESULT)
    body = table(doc)
    if ISOLATE_RESULT.exists():
        body += "\n\n" + isolate_table(read_result(ISOLATE_RESULT))
    if COST_RESULT.exists():
        body += "\n\n" + cost_table(read_result(COST_RESULT))
    replace_block(README, BLOCK, body, missing="append")
    print(f"wrote the bias table into {README}")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--write-docs", action="store_true")
    ap.add_argument("--frames", type=int, default=100)
    ap.add_argument("--tail", type=int, default=50)
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--with-random", action="store_true", help="also the suite's GA from a random population")
    ap.add_argument("--isolate", action="store_true", help="the isolating experiment -> bench_bias_isolate.json")
    ap.add_argument("--cost", action="store_true", help="CPU per generation of COST_VARIANTS -> bench_bias_cost.json")
    ap.add_argument("--out", type=Path, default=RESULT, help="where the grid's JSON goes")
    a = ap.parse_args()
    if a.write_docs:
        write_docs()
        return 0
    if a.isolate:
        with LoadSampler() as load:
            figures = isolate((0.8, 1.1, 1.4))
        write_result(ISOLATE_RESULT, figures, load=load, command=sys.argv)
        print(f"wrote {ISOLATE_RESULT}")
        return 0
    if a.cost:
        with LoadSampler() as load:
            figures = cost()
        write_result(COST_RESULT, figures, load=load, command=sys.argv)
        print(f"wrote {COST_RESULT}")
        return 0
    if a.with_random:
        CONFIGS.append(("suite", "random"))
    depths = (0.8, 1.4) if a.quick else (0.8, 1.1, 1.4)
    seeds = range(2 if a.quick else a.seeds)
    t0 = time.perf_counter()
    with LoadSampler() as load:
        figures = measure(depths, seeds, a.frames, a.tail)
    print(
        f"passed: {figures['passed']}; MFF on == off: {figures['mff_on_equals_off']}; {time.perf_counter() - t0:.0f} s"
    )
    if not a.quick:
        write_result(a.out, figures, load=load, command=sys.argv)
        print(f"wrote {a.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
