"""How often does a FRESH 1-Step GA stall, and on what? (issue #17's respawn test, isolated from the servo.)

In ``tests/graph/test_reliability_faults.py::test_vs_run_respawned_recognition_reacquires_and_the_run_completes``
vs-recognition is SIGKILLed at ~2.0-2.5 s of E1 and respawned: a new GA (the scenario's seed, population 100)
starts from a random population while the arm holds still. Usually it is valid after 0.6-2.8 s; once it sat at
F = 0.54 for 6.4 s, just above ``reseed_threshold`` 0.5, so re-seeding never started. This benchmark asks how
likely that is, without ROS and without the servo: the arm is put (vs_sim's pure core) at joint configurations
that a recorded E1 passes through between ``--t0`` and ``--t1`` s of sim time, one still stereo pair is rendered
there, exactly as vs-sim renders it from the scenario's parameters (static camera, so MFF off), and a fresh
``Recogniser`` (the node's settings from the scenario's parameters, one seed per run) runs ``--generations``
generations on that pair. Per run: the generations until the estimate is first valid, whether it stalled (not
valid within ``--stall`` generations = 4 s at 30 fps), the best fitness then, and where the stalled model sits
against the true c_T_m (pose error, and for each model ball the true ball it lies on).

Configurations: ``suite`` (the node's default GA), ``paper`` (``ga_preset: paper``), ``suite_reseed_0.7``
(the suite's GA re-seeding while the estimate is invalid, ``reseed_threshold`` 0.7 instead of 0.5).

Issue #18 asks why the paper preset's plain GA rarely acquires. The isolating configurations change one thing at
a time: against ``paper``, the sample pattern (``paper_wide_pattern``: the first, wide pattern; ``paper_disc_pattern``:
the refs' whole disc and a wide strip), the population (``paper_pop400``), the search box (``paper_box_eps0.2``,
``paper_box_small``, and ``paper_wide_pattern_box_small``); against ``suite``, one of its extras off at a time
(``suite_without_guide_weight`` ... ``suite_without_reseed_fraction``). Because F's scale changes with the
pattern, each run also reports when the estimate first came within 10 mm and 3° of the truth ("near"). The paper
only ever starts from a stated pose: ``paper_start_near`` / ``near2`` / ``near4`` draw the first population round
each start's true pose and keep the whole search box (what the preset ``paper`` does),
``paper_box_near`` / ``near2`` / ``near4`` search only a box round it (smaller mutation steps too), and
``paper_low_pressure`` / ``paper_one_gene`` change the selection and the mutation, which the paper leaves to its
references::

    .venv/bin/python benchmarks/bench_fresh_ga.py --mcap /tmp/e1x/run.mcap --cameras ideal --starts 8 --seeds 4 \
        --configs paper paper_wide_pattern ... --out benchmarks/results/bench_fresh_ga_isolate.json

    .venv/bin/vs-run e1_step --out /tmp/e1x                # the recorded E1 whose joint states are used (~1 min)
    .venv/bin/python benchmarks/bench_fresh_ga.py --mcap /tmp/e1x/run.mcap   # -> results/bench_fresh_ga.json
    .venv/bin/python benchmarks/bench_fresh_ga.py --summary  # the table again, from the JSON (no measuring)
    .venv/bin/python benchmarks/bench_fresh_ga.py --out benchmarks/results/bench_fresh_ga_rods.json \
        --write-docs bench_fresh_ga_rods          # a table into vs_recognition/README.md

The graph test runs E1 without ``--preset``: ideal cameras (vs-sim ``realistic: false``), the suite's GA.
``--cameras realistic`` renders through the suite preset's imperfect cameras instead (``realistic: true``; one
frozen pair: its noise does not change from generation to generation as it would in a run).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from vs_analysis.history import load_recording
from vs_bringup import scenario as sc
from vs_interfaces.contract import MARKER_BALL_RADIUS, MARKER_BALLS, TOPICS
from vs_interfaces.provenance import LoadSampler, provenance_line, read_result, replace_block, write_result
from vs_interfaces.se3 import psi_to_se3, se3_to_psi
from vs_recognition import params as rec_params
from vs_recognition import settings as rec_node_settings
from vs_recognition.model import ball_centres
from vs_recognition.recogniser import Recogniser
from vs_sim import settings as sim_node_settings
from vs_sim.core import Simulator

HERE = Path(__file__).resolve().parent
RESULT = HERE / "results" / "bench_fresh_ga.json"
README = HERE.parent / "vs_recognition" / "README.md"
BALLS = list(MARKER_BALLS)  # red, green, blue: the model's ball order


#: configuration name -> vs-recognition parameters over the scenario's
def _pattern(n: int, inner: tuple[float, float], outer: tuple[float, float]) -> dict[str, Any]:
    """The fitness' sample pattern: n points on each ball's disc band ``inner`` and n in the strip ``outer``."""
    return {"samples_inner": n, "samples_outer": n, "inner_radii": list(inner), "outer_radii": list(outer)}


CONFIGS: dict[str, dict[str, Any]] = {
    "suite": {"ga_preset": "suite"},
    "paper": {"ga_preset": "paper"},
    "suite_reseed_0.7": {"ga_preset": "suite", "reseed_threshold": 0.7},
    # issue #18: why the paper's plain GA rarely acquires -- one change at a time against "paper"
    # the first sample pattern (sessions 1-2: wide inner disc and strip, 32 + 32 points), a basin wider than the rim's
    "paper_wide_pattern": {"ga_preset": "paper", **_pattern(32, (0.4, 0.95), (1.05, 1.35))},
    # the refs' model read literally: the whole disc, and a strip as wide again
    "paper_disc_pattern": {"ga_preset": "paper", **_pattern(64, (0.0, 0.95), (1.05, 1.5))},
    "paper_pop400": {"ga_preset": "paper", "population": 400},
    # the search box: orientation +-0.2 instead of +-0.35 (quaternion vector part: +-23 deg instead of +-41 deg; the
    # E1 starts have eps2 down to -0.16)
    "paper_box_eps0.2": {
        "ga_preset": "paper",
        "box_min": [-0.35, -0.30, 0.60, -0.2, -0.2, -0.2],
        "box_max": [0.35, 0.30, 1.60, 0.2, 0.2, 0.2],
    },
    # and the position too: x, y +-0.1 m, z 0.8-1.2 m
    "paper_box_small": {
        "ga_preset": "paper",
        "box_min": [-0.1, -0.1, 0.8, -0.2, -0.2, -0.2],
        "box_max": [0.1, 0.1, 1.2, 0.2, 0.2, 0.2],
    },
}
# the suite without one of its extras at a time (which one makes the suite's GA acquire where the paper's does not)
for _extra, _off in (
    ("guide_weight", 0.0),
    ("pivot_rate", 0.0),
    ("ray_rate", 0.0),
    ("hinge_sweep", 0),
    ("reseed_fraction", 0.0),
    ("restart_patience", 0),
):
    CONFIGS[f"suite_without_{_extra}"] = {"ga_preset": "suite", _extra: _off}
# no re-seeding until 90 frames of a fresh population not yet found (the default waits 3 frames in any case)
CONFIGS["suite_reseed_patience_start_90"] = {"ga_preset": "suite", "reseed_patience_start": 90}
# issue #13: the model's rods (self_occlusion balls_rods, the default since the exact ray test) against balls only
CONFIGS["suite_self_occlusion_balls"] = {"ga_preset": "suite", "self_occlusion": "balls"}
CONFIGS["paper_wide_pattern_box_small"] = {
    **CONFIGS["paper_wide_pattern"],
    "box_min": CONFIGS["paper_box_small"]["box_min"],
    "box_max": CONFIGS["paper_box_small"]["box_max"],
}
# The paper never acquires from a random start: every experiment starts at a stated c_psi_m(0) (Sec. 4.3), and how
# its population was initialised is not said. "box_around_truth" (a bench key, not a vs-recognition parameter): the
# search box (so the initial population) is this start's true psi +- these half widths [x, y, z m, eps1..3], i.e. a
# known start pose. near2 has about paper_box_small's volume, but centred on the truth instead of on the view axis.
_NEAR = list(rec_params.DEFAULTS["start_half_width"])  # the preset paper's first-population half widths
CONFIGS["paper_box_near"] = {"ga_preset": "paper", "box_around_truth": _NEAR}
CONFIGS["paper_box_near2"] = {"ga_preset": "paper", "box_around_truth": [2 * h for h in _NEAR]}
CONFIGS["paper_box_near4"] = {"ga_preset": "paper", "box_around_truth": [4 * h for h in _NEAR]}
# A box round the truth also confines the search and shrinks every mutation step (they scale with the box).
# "start_around_truth" (a bench key): only the first population is drawn round this start's true psi (vs-recognition
# initial_population start, start_c_psi_m = the truth, start_half_width = these), the whole search box and its
# steps are kept -- what the preset paper does with the stated start pose.
for _k, _f in (("", 1), ("2", 2), ("4", 4)):
    CONFIGS[f"paper_start_near{_k}"] = {"ga_preset": "paper", "start_around_truth": [_f * h for h in _NEAR]}
# the selection pressure and the mutation's shape, which the paper leaves to its ref. [3] (ours were tuned with the
# suite's extras on): a weaker selection; about one gene mutated per child, with larger steps
CONFIGS["paper_low_pressure"] = {"ga_preset": "paper", "tournament": 2, "elite": 1}
CONFIGS["paper_one_gene"] = {"ga_preset": "paper", "gene_mutation_rate": 0.17, "sigma_max": 0.5}
#: "near the truth": the estimate within this position [m] and rotation [deg] error (a criterion on the pose, not
#: on F, whose scale changes with the sample pattern)
NEAR_M, NEAR_DEG = 0.010, 3.0


# --- the start configurations -------------------------------------------------------------------------------
def start_configurations(mcap: Path, t0: float, t1: float, n: int) -> list[dict[str, Any]]:
    """``n`` frames of the recording evenly spread over [t0, t1] s: their frame joint state q and the true
    c_T_m recorded with them (ψ)."""
    rec = load_recording(mcap, topics={TOPICS.frame_joint_states, TOPICS.gt_c_T_m})
    js = rec.stream(TOPICS.frame_joint_states)
    gt = rec.stream(TOPICS.gt_c_T_m)
    t = js.stamps * 1e-9
    idx = np.flatnonzero((t >= t0 - 1e-6) & (t <= t1 + 1e-6))
    if len(idx) < n:
        raise SystemExit(f"{mcap}: only {len(idx)} frame joint states in [{t0}, {t1}] s, {n} wanted")
    pick = idx[np.unique(np.round(np.linspace(0, len(idx) - 1, n)).astype(int))]
    gt_at = {int(s): m for s, m in zip(gt.stamps, gt.msgs)}
    out = []
    for i in pick:
        stamp = int(js.stamps[i])
        row: dict[str, Any] = {"t": round(float(t[i]), 4), "q": list(map(float, js.msgs[i].position))}
        m = gt_at.get(stamp)
        if m is not None:
            p, o = m.pose.position, m.pose.orientation
            T = pin.XYZQUATToSE3(np.array([p.x, p.y, p.z, o.x, o.y, o.z, o.w]))
            row["recorded_c_psi_m"] = se3_to_psi(T).tolist()
        out.append(row)
    return out


# --- one run ----------------------------------------------------------------------------------------------
def stalled_pose(rec: Recogniser, psi: np.ndarray, truth: pin.SE3, images) -> dict[str, Any]:
    """Where the estimate ψ sits against the truth: position and rotation error, each model ball's match and
    the true ball it lies on (nearest centre; 'none' farther than one ball radius from every true ball)."""
    T = psi_to_se3(psi)
    d_rot = pin.log3(truth.rotation.T @ T.rotation)  # in Σ_M of the truth
    est_b = ball_centres(psi)[0]
    true_b = ball_centres(se3_to_psi(truth))[0]
    dist = np.linalg.norm(est_b[:, None, :] - true_b[None, :, :], axis=2)  # (model ball, true ball)
    _, _, match = rec.fitness.evaluate(np.asarray(psi)[None], *images)
    on, label = [], []
    for k, name in enumerate(BALLS):
        j = int(dist[k].argmin())
        on.append(BALLS[j] if dist[k, j] <= MARKER_BALL_RADIUS else "none")
        d = dist[k, j] * 1e3
        label.append(f"{name} on {BALLS[j]}" if on[-1] != "none" else f"{name} off ({d:.0f} mm from {BALLS[j]})")
    return {
        "psi": np.round(psi, 5).tolist(),
        "position_error_mm": np.round((T.translation - truth.translation) * 1e3, 1).tolist(),
        "rotation_error_deg": round(float(np.degrees(np.linalg.norm(d_rot))), 1),
        "rotation_axis_m": np.round(d_rot / max(np.linalg.norm(d_rot), 1e-12), 3).tolist(),
        "ball_match": dict(zip(BALLS, np.round(match[0], 3).tolist())),
        "ball_offset_mm": dict(zip(BALLS, np.round(np.diag(dist) * 1e3, 1).tolist())),
        "ball_on": dict(zip(BALLS, on)),  # model ball -> the true ball it lies on
        "label": ", ".join(label),  # model ball -> nearest true ball, distance
    }


def near(T: pin.SE3, truth: pin.SE3) -> bool:
    """Within ``NEAR_M`` and ``NEAR_DEG`` of the true pose."""
    d_rot = np.degrees(np.linalg.norm(pin.log3(truth.rotation.T @ T.rotation)))
    return bool(np.linalg.norm(T.translation - truth.translation) <= NEAR_M and d_rot <= NEAR_DEG)


def run_once(settings, rig, images, truth: pin.SE3, generations: int, stall: int) -> dict[str, Any]:
    """A fresh Recogniser on one still pair for ``generations`` generations (MFF off: the camera is still)."""
    rec = Recogniser(rig, settings.ga, settings.fitness, settings.valid_threshold)
    first_valid = None
    reseeded = 0
    fit_at_stall = None
    psi_at_stall = None
    trace = []
    first_near = None
    for g in range(1, generations + 1):
        e = rec.step(*images)
        reseeded += e.reseeded
        if g % 10 == 0:
            trace.append(round(e.fitness, 3))
        if e.valid and first_valid is None:
            first_valid = g
        if first_near is None and near(psi_to_se3(e.psi), truth):
            first_near = g
        if first_valid is not None and first_near is not None:
            break  # what happens after it is valid and near the truth is not the question
        if g == stall:
            fit_at_stall, psi_at_stall = e.fitness, np.asarray(e.psi).copy()
    stalled = first_valid is None or first_valid > stall
    out: dict[str, Any] = {
        "generations_to_valid": first_valid,
        "generations_to_near": first_near,
        "stalled": stalled,
        "immigrants": int(reseeded),
        "final_fitness": round(e.fitness, 4),
        "final_valid": bool(e.valid),
        "fitness_every_10": trace,
    }
    if stalled and psi_at_stall is not None:
        out["stall_fitness"] = round(float(fit_at_stall), 4)
        out["stall_estimate"] = stalled_pose(rec, psi_at_stall, truth, images)
    out["final_estimate_error_mm"] = round(
        float(np.linalg.norm(psi_to_se3(e.psi).translation - truth.translation)) * 1e3, 1
    )
    return out


# --- the summary ------------------------------------------------------------------------------------------
def summarise(runs: list[dict[str, Any]], horizon: int) -> dict[str, Any]:
    """Per configuration: runs, stalls (and the fraction), the runs valid within the horizon and their
    generations to valid (median, p90, max; nearest-rank p90), and the stalled runs' best fitness."""
    out: dict[str, Any] = {}
    for name in dict.fromkeys(r["config"] for r in runs):
        rs = [r for r in runs if r["config"] == name]
        g = sorted(r["generations_to_valid"] for r in rs if r["generations_to_valid"] is not None)
        stalls = [r for r in rs if r["stalled"]]
        out[name] = {
            "runs": len(rs),
            "stalled": len(stalls),
            "stall_fraction": len(stalls) / len(rs) if rs else 0.0,
            "valid_within_horizon": len(g),
            "horizon": horizon,
            "gens_to_valid_median": float(np.median(g)) if g else None,
            "gens_to_valid_p90": g[int(np.ceil(0.9 * len(g))) - 1] if g else None,
            "gens_to_valid_max": g[-1] if g else None,
            "stall_fitness": sorted(r["stall_fitness"] for r in stalls if "stall_fitness" in r),
        }
        near_g = sorted(r["generations_to_near"] for r in rs if r.get("generations_to_near") is not None)
        if any("generations_to_near" in r for r in rs):  # runs recorded before the criterion existed have none
            out[name]["near_within_horizon"] = len(near_g)
            out[name]["gens_to_near_median"] = float(np.median(near_g)) if near_g else None
    return out


def table(figures: dict[str, Any]) -> str:
    s = figures["summary"]
    stall = figures["stall_generations"]
    lines = [
        f"| config | runs | stalled (> {stall} gen) | stall fraction | valid by {figures['generations']} | "
        f"gens to valid median / p90 / max | stalled best F | near the truth (≤ {NEAR_M * 1e3:g} mm, ≤ {NEAR_DEG:g}°) "
        "by the end, gens median |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for name, r in s.items():
        gv = (
            "–"
            if r["gens_to_valid_median"] is None
            else (f"{r['gens_to_valid_median']:g} / {r['gens_to_valid_p90']} / {r['gens_to_valid_max']}")
        )
        sf = ", ".join(f"{f:.2f}" for f in r["stall_fitness"]) or "–"
        nr = (
            "not recorded"
            if "near_within_horizon" not in r
            else f"{r['near_within_horizon']}, {r['gens_to_near_median'] if r['gens_to_near_median'] else '–'}"
        )
        lines.append(
            f"| {name} | {r['runs']} | {r['stalled']} | {r['stall_fraction']:.3f} | {r['valid_within_horizon']} | "
            f"{gv} | {sf} | {nr} |"
        )
    return "\n".join(lines)


def stall_lines(figures: dict[str, Any]) -> str:
    lines = []
    for r in figures["runs"]:
        if r["stalled"] and "stall_estimate" in r:
            e = r["stall_estimate"]
            lines.append(
                f"  {r['config']:17s} t={r['t']:.3f} s seed {r['seed']}: F {r['stall_fitness']:.3f} "
                f"[{e['label']}] match {e['ball_match']} |dp| {np.linalg.norm(e['position_error_mm']):.0f} mm "
                f"rot {e['rotation_error_deg']:.0f} deg about {e['rotation_axis_m']}; "
                f"valid at {r['generations_to_valid']}, final F {r['final_fitness']:.3f}"
            )
    return "\n".join(lines)


# --- main -------------------------------------------------------------------------------------------------
#: camera set -> the vs-run preset whose vs-sim parameters render it (None: the scenario's own, as the graph test)
CAMERAS: dict[str, str | None] = {"ideal": None, "realistic": "suite"}


def config_params(name: str, truth: pin.SE3) -> dict[str, Any]:
    """Configuration ``name``'s vs-recognition parameters at a start whose true marker pose is ``truth`` (a
    ``box_around_truth`` becomes the box_min / box_max round the true psi)."""
    params = dict(CONFIGS[name])
    psi = se3_to_psi(truth)
    if (half := params.pop("box_around_truth", None)) is not None:
        params["box_min"] = (psi - np.asarray(half)).round(6).tolist()
        params["box_max"] = (psi + np.asarray(half)).round(6).tolist()
    if (half := params.pop("start_around_truth", None)) is not None:
        params |= {"initial_population": "start", "start_c_psi_m": psi.round(6).tolist(), "start_half_width": half}
    return params


def measure_cameras(a: argparse.Namespace, cameras: str, starts: list[dict[str, Any]], seeds: list[int]) -> list:
    """Every (start, configuration, seed) run on the pairs vs-sim renders with ``cameras``."""
    s = sc.load(a.scenario, preset=CAMERAS[cameras])
    sim_settings = sim_node_settings.build(sc.node_params(s, "sim"))
    rec_values = sc.node_params(s, "recognition")
    configs = [c for c in CONFIGS if not a.configs or c in a.configs]
    runs = []
    sim = Simulator(sim_settings.config)
    try:
        for st in starts:
            sim.reset(st["q"])
            sim.set_marker_pose(sim_settings.w_T_m)
            frame = sim.render_frame()
            truth = frame.c_T_m
            st["c_psi_m"] = se3_to_psi(truth).tolist()
            if "recorded_c_psi_m" in st:  # the recording's ground truth at that frame vs the rendered pose
                st["recorded_vs_rendered_mm"] = round(
                    float(np.linalg.norm(np.subtract(st["recorded_c_psi_m"][:3], st["c_psi_m"][:3]))) * 1e3, 3
                )
            images = (frame.left, frame.right)
            for name in configs:
                label = name if cameras == "ideal" else f"{name} ({cameras})"
                for seed in seeds:
                    settings = rec_node_settings.build({**rec_values, **config_params(name, truth), "seed": seed})
                    t_cpu = time.process_time()
                    r = run_once(settings, sim.rig, images, truth, a.generations, a.stall)
                    r = {"config": label, "cameras": cameras, "t": st["t"], "seed": seed, **r}
                    r["cpu_s"] = round(time.process_time() - t_cpu, 2)
                    runs.append(r)
                    stall = (
                        f"  STALL F {r['stall_fitness']:.3f} [{r['stall_estimate']['label']}]" if r["stalled"] else ""
                    )
                    print(
                        f"  t={st['t']:.3f} {label:28s} seed {seed:2d}: valid at {r['generations_to_valid']}{stall}",
                        flush=True,
                    )
    finally:
        sim.close()
    return runs


def measure(a: argparse.Namespace) -> dict[str, Any]:
    starts = start_configurations(Path(a.mcap), a.t0, a.t1, a.starts)
    seeds = list(range(1, a.seeds + 1))
    runs = []
    for cameras in a.cameras:
        runs += measure_cameras(a, cameras, starts, seeds)
    s = sc.load(a.scenario)
    return {
        "scenario": a.scenario,
        "mcap": str(a.mcap),
        "window_s": [a.t0, a.t1],
        "starts": starts,
        "seeds": seeds,
        "generations": a.generations,
        "stall_generations": a.stall,
        "configs": {c: CONFIGS[c] for c in CONFIGS if not a.configs or c in a.configs},
        "cameras": {c: CAMERAS[c] for c in a.cameras},
        "recognition_params": {k: v for k, v in sc.node_params(s, "recognition").items() if k != "seed"},
        "runs": runs,
        "summary": summarise(runs, a.generations),
    }


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--mcap", default="/tmp/e1x/run.mcap", help="a recorded E1 (vs-run e1_step --out DIR)")
    ap.add_argument("--scenario", default="e1_step")
    ap.add_argument("--cameras", nargs="+", default=list(CAMERAS), choices=list(CAMERAS), help="ideal: as in the test")
    ap.add_argument("--t0", type=float, default=1.8)
    ap.add_argument("--t1", type=float, default=3.0)
    ap.add_argument("--starts", type=int, default=24)
    ap.add_argument("--seeds", type=int, default=12, help="GA seeds 1..N")
    ap.add_argument("--generations", type=int, default=300)
    ap.add_argument("--stall", type=int, default=120, help="not valid within this many generations = stalled")
    ap.add_argument("--configs", nargs="*", default=None, help=f"subset of {list(CONFIGS)}")
    ap.add_argument("--out", default=str(RESULT))
    ap.add_argument("--summary", action="store_true", help="only print the table from --out")
    ap.add_argument(
        "--write-docs",
        metavar="BLOCK",
        help="write the table from --out into the block BLOCK of vs_recognition/README.md (no measuring)",
    )
    a = ap.parse_args()
    if a.write_docs:
        doc = read_result(a.out)
        source = Path(a.out).resolve().relative_to(HERE.parent)
        body = f"`{source}`:\n\n{table(doc['figures'])}\n\n({provenance_line(doc)}.)"
        replace_block(README, a.write_docs, body)
        print(f"wrote the block {a.write_docs} of {README}")
        return 0
    if a.summary:
        figures = read_result(a.out)["figures"]
    else:
        t0 = time.perf_counter()
        with LoadSampler() as load:
            figures = measure(a)
        figures["wall_s"] = round(time.perf_counter() - t0, 1)
        write_result(a.out, figures, load=load, command=sys.argv)
        print(f"wrote {a.out} ({figures['wall_s']:.0f} s)")
    print(table(figures))
    print(stall_lines(figures))
    return 0


if __name__ == "__main__":
    sys.exit(main())
