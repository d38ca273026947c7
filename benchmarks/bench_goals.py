"""The goals table of issue #15, measured: every row by one run of this script, written to
benchmarks/results/goals.json (with provenance) and into README.md's <!-- bench_goals:begin/end --> block.

    .venv/bin/python benchmarks/bench_goals.py                # ~5 min: measure, write the JSON and the README
    .venv/bin/python benchmarks/bench_goals.py --full         # 60 s lockstep runs too (~9 min)
    .venv/bin/python benchmarks/bench_goals.py --docs-only    # the README block from the JSON

Rows (320x240 stereo, 30 fps, population 100, recorder on, images not recorded, E1 = `vs-run e1_step`):

    whole graph RTF, lockstep                 bench_graph run lockstep:off
    whole graph in realtime: RTF, and frames lost anywhere in 60 s (sim late / slipped, recognition dropped,
                                              command missing: the nodes' /diagnostics + the recording)
    one stereo pair rendered                  bench_budget's render stage (Simulator.render_frame, thread CPU)
    one GA generation, population 100 / 400   bench_budget's GA stage (Recogniser.step minus MFF, tracking E1)
    image stamp -> command, lockstep          median / p99 of the lockstep run's recording
    the same graph at 640x480, lockstep RTF   bench_graph run lockstep:off:640x480
and, without a goal, the overload case of item 3: realtime at 640x480 with population 400 (newest frame wins:
recognition drops pairs; no command applied older than command_timeout: vs-sim refuses and counts them).

A goal not met gets its reason, measured: the per-stage budget of the same sitting (bench_budget.measure), the
CPU each node used in the graph runs (bench_graph.cpu_cores), an isolating realtime run with population 24, and
the GA's cost with the first, lighter fitness pattern (bench_bias.cost).
Figures measured while the load average says the machine is not quiet are marked so (provenance.quiet).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
if str(HERE) not in sys.path:
    sys.path.insert(0, str(HERE))

import bench_bias  # noqa: E402
import bench_budget  # noqa: E402
import bench_graph  # noqa: E402

from vs_interfaces.provenance import LoadSampler, provenance_line, read_result, replace_block, write_result  # noqa: E402

RESULT = ROOT / "benchmarks" / "results" / "goals.json"
README = ROOT / "README.md"
BLOCK = "bench_goals"  # <!-- bench_goals:begin --> ... :end -->
FRAME_MS = 1000.0 / 30.0


def stage(budget: dict, name: str) -> float:
    return next(float(r["cpu_ms_under_load"]) for r in budget["stages"] if r["stage"] == name)


def graph(cfg: str, duration: float) -> dict:
    return bench_graph.run_configs([cfg], duration)[0]


def measure(frames: int, lockstep_s: float, realtime_s: float) -> dict:
    budget = {
        "320x240_pop100": bench_budget.measure(frames, 320, 240, 100),
        "320x240_pop400": bench_budget.measure(max(6, frames // 2), 320, 240, 400),
        "640x480_pop100": bench_budget.measure(max(6, frames // 3), 640, 480, 100),
    }
    runs = {
        "lockstep": graph("lockstep:off", lockstep_s),
        "realtime": graph("realtime:off", realtime_s),
        # the isolating run of the realtime row: the same graph with a quarter of the individuals (>= elite +
        # hinge_sweep)
        "realtime_pop24": graph("realtime:off::24", realtime_s / 3),
        "lockstep_640x480": graph("lockstep:off:640x480", lockstep_s / 2),
        "overload_realtime_640x480_pop400": graph("realtime:off:640x480:400", realtime_s / 2),
    }
    # the GA row's reason: what the fitness #13 needs costs against the first, lighter pattern (same sitting)
    ga_cost = bench_bias.cost(pairs=4, block=20)
    return {
        "budget_frames": frames,
        "lockstep_s": lockstep_s,
        "realtime_s": realtime_s,
        "budget": budget,
        "runs": runs,
        "ga_cost": ga_cost,
    }


def _reason_chain(b: dict, need_ms: float, rtf: float | None = None) -> str:
    """Why a real-time factor falls short: the CPU of one frame's chain (the budget) against what the goal
    allows, and with the run's RTF, the wall time one frame took (the rest: DDS hops, wake-ups, other load)."""
    top = sorted(b["stages"], key=lambda r: -r["cpu_ms_under_load"])[:3]
    parts = ", ".join(f"{r['stage']} {r['cpu_ms_under_load']:.1f}" for r in top)
    out = (
        f"one frame's chain costs {b['total_cpu_ms_under_load']:.1f} ms CPU ({parts} ms) against {need_ms:.1f} ms "
        "for the goal"
    )
    if rtf:
        out += f"; the run took {FRAME_MS / rtf:.1f} ms wall per frame"
    return out


def _losses(run: dict, after_pct: str = "") -> str:
    """What a realtime run lost, as the goals table states it: "P %{after_pct} (late / slipped, dropped, missing of
    due)"."""
    lo = run["losses"]
    return (
        f"{100 * (lo['dropped_anywhere_fraction'] or 0):.1f} %{after_pct} ({lo['sim_late_frames']} / "
        f"{lo['sim_slipped_frames']}, {lo['recognition_dropped_frames']}, {lo['commands_missing']} of "
        f"{lo['frames_due']})"
    )


def _cpu_ms_per_frame(cores: float, rtf: float) -> float:
    """CPU ms per frame of processes that used ``cores`` while the sim ran at ``rtf``."""
    return cores * FRAME_MS / rtf


def _cores(run: dict, budget: dict | None = None, need_ms: float | None = None) -> str:
    """The CPU the graph's processes used while it ran (bench_graph.cpu_cores), or nothing for an older file; with
    the budget and the frame time the goal allows: the graph's CPU per frame, what of it lies outside the pure
    cores' budget, and the two cores' CPU the goal leaves per frame."""
    c = run.get("cpu_cores") or {}
    if not c.get("total"):
        return ""
    per = ", ".join(f"{n.removeprefix('vs-')} {v:.2f}" for n, v in sorted(c["per_node"].items(), key=lambda x: -x[1]))
    out = f"; its nodes used {c['total']:.2f} of the 2 cores ({per})"
    if budget is not None and need_ms is not None and run.get("rtf"):
        per_frame = _cpu_ms_per_frame(c["total"], run["rtf"])
        outside = per_frame - budget["total_cpu_ms_under_load"]
        out += (
            f": {per_frame:.1f} ms CPU per frame, {outside:.1f} ms of it outside the pure cores' budget (DDS, "
            f"executors, rclpy callbacks: the table below), against 2 × {need_ms:.1f} ms of the 2 cores per frame "
            "that the goal leaves"
        )
    return out


def _isolated(run: dict | None) -> str:
    """The realtime row's isolating run: the same graph with population 24."""
    if not run:
        return ""
    return f"; the same graph with population 24: RTF {run['rtf']:.2f}, {_losses(run, ' lost')}" + _cores(run)


def _ga_cost(cost: dict | None) -> str:
    """The GA row's isolating figures: bench_bias.cost's variants in the same sitting (process CPU, paired)."""
    if not cost:
        return ""
    parts = []
    for row in cost["rows"]:
        v = {x["variant"]: x for x in row["variants"]}
        first = next(x for name, x in v.items() if name.startswith("first pattern"))
        balls = next(x for name, x in v.items() if name.startswith("balls only"))
        parts.append(
            f"population {row['population']}: {first['ms']:.2f} ms with the first pattern (32+32 points, no "
            f"self-occlusion), the default costs {first['default_over_this']['median']:.2f}× that "
            f"({balls['default_over_this']['median']:.2f}× the balls-only model)"
        )
    return (
        "; " + "; ".join(parts) + " (`bench_bias.py --cost` variants, paired): the 128+128-point rim and the "
        "rods' model are what the bias bounds of #13 need"
    )


def rows(doc: dict) -> list[dict]:
    """The goals table: figure, measured value, goal, met, and for an unmet goal the measured reason."""
    f = doc["figures"]
    b100, b400, b640 = (f["budget"][k] for k in ("320x240_pop100", "320x240_pop400", "640x480_pop100"))
    r = f["runs"]
    out = []

    def row(figure, value, goal, met, reason):
        met = bool(met)
        out.append({"figure": figure, "measured": value, "goal": goal, "met": met, "reason": "" if met else reason})

    rtf = r["lockstep"]["rtf"] or 0.0
    reason = (
        _reason_chain(b100, FRAME_MS / 1.5, rtf)
        + _cores(r["lockstep"], b100, FRAME_MS / 1.5)
        + " (and in lockstep each frame's render, GA and servo run one after another)"
    )
    row("whole graph real-time factor, lockstep", f"{rtf:.2f}", "≥ 1.5", rtf >= 1.5, reason)
    rt, lo = r["realtime"], r["realtime"]["losses"]
    lost = lo["dropped_anywhere_fraction"]
    row(
        f"whole graph in realtime mode: RTF, frames lost anywhere in {rt['sim_s']:.0f} s sim (sim late / slipped, "
        "recognition dropped, command missing)",
        f"{rt['rtf']:.2f}, {_losses(rt)}",
        "≥ 1.0, ≤ 0.5 %",
        (rt["rtf"] or 0) >= 1.0 and lost is not None and lost <= 0.005,
        _reason_chain(b100, FRAME_MS, rt["rtf"]) + _cores(rt, b100, FRAME_MS) + _isolated(r.get("realtime_pop24")),
    )
    render = stage(b100, "render")
    gl = b100["profile"]["getCameraImage_fraction_of_render"] or 0.0
    row(
        "one stereo pair rendered (same images: painted floor, tests pin the pixels)",
        f"{render:.1f} ms CPU",
        "≤ 5 ms",
        render <= 5.0,
        f"TinyRenderer's getCameraImage is {100 * gl:.0f} % of it (with the floor painted: its per-image fixed "
        "cost, the marker's and the arm's triangles)",
    )
    g100, g400 = stage(b100, "GA"), stage(b400, "GA")
    fit = b100["profile"]["fitness_fraction_of_recogniser_step"] or 0.0
    row(
        "one GA generation, tracking, population 100 / 400",
        f"{g100:.2f} / {g400:.2f} ms CPU",
        "≤ 1.0 / ≤ 1.8 ms",
        g100 <= 1.0 and g400 <= 1.8,
        f"the fitness (sampling the images) is {100 * fit:.0f} % of the GA step" + _ga_cost(f.get("ga_cost")),
    )
    ic = r["lockstep"]["image_to_command_ms"] or {}
    med, p99 = ic.get("median", float("nan")), ic.get("p99", float("nan"))
    row(
        "image stamp → command, lockstep, median / p99",
        f"{med:.1f} / {p99:.1f} ms",
        "≤ 6 / ≤ 12 ms",
        med <= 6.0 and p99 <= 12.0,
        f"the path holds receive {stage(b100, 'receive (CDR + conversion)'):.1f} + GA {g100:.1f} + MFF "
        f"{stage(b100, 'MFF'):.1f} + servo {stage(b100, 'servo'):.1f} ms CPU and two DDS hops, on 2 cores shared "
        "with vs-sim and the recorder",
    )
    r640 = r["lockstep_640x480"]["rtf"] or 0.0
    row(
        "the same graph at 640×480: lockstep RTF",
        f"{r640:.2f}",
        "≥ 1.0",
        r640 >= 1.0,
        f"render {stage(b640, 'render'):.1f} ms CPU per frame at 640×480; " + _reason_chain(b640, FRAME_MS, r640),
    )
    return out


def overload_line(doc: dict) -> str:
    o = doc["figures"]["runs"]["overload_realtime_640x480_pop400"]
    lo, ic = o["losses"], o["image_to_command_ms"] or {}
    fr = lo["fractions"]
    return (
        f"Overload (item 3: realtime, 640×480, population 400, {o['sim_s']:.0f} s sim): RTF {o['rtf']:.2f}; of "
        f"{lo['frames_due']} frames due, {100 * fr['sim_slipped_frames']:.1f} % slipped and "
        f"{100 * fr['sim_late_frames']:.1f} % late in vs-sim, {100 * fr['recognition_dropped_frames']:.1f} % "
        f"dropped by vs-recognition (newest frame wins: {lo['recognition_pairs_processed']} pairs processed), "
        f"{100 * fr['commands_missing']:.1f} % without a command; image → command median "
        f"{ic.get('median', float('nan')):.1f} ms, max {ic.get('max', float('nan')):.1f} ms; {lo['stale_stops']} "
        "commands refused by vs-sim as older than command_timeout (q_dot_d = 0 applied instead)."
    )


def node_table(doc: dict) -> list[str]:
    """Per node, CPU ms per frame in the graph runs (cores used x wall ms per frame: what the process spent,
    DDS, executor and rclpy included) beside the in-process budget of its stages (the pure cores only): the
    difference is what the ROS 2 plumbing costs. Empty for a results file without ``cpu_cores``."""
    f = doc["figures"]
    b = f["budget"]["320x240_pop100"]
    runs = [(name, f["runs"].get(name)) for name in ("lockstep", "realtime", "realtime_pop24")]
    runs = [(name, r) for name, r in runs if r and (r.get("cpu_cores") or {}).get("total") and r.get("rtf")]
    if not runs:
        return []
    stages: dict[str, float] = {}
    for r in b["stages"]:
        stages[r["node"]] = stages.get(r["node"], 0.0) + float(r["cpu_ms_under_load"])
    head = " | ".join(f"{name} graph, ms CPU per frame" for name, _ in runs)
    lines = [
        f"| node | in-process budget of its stages, ms CPU per frame | {head} |",
        "|---|---|" + "---|" * len(runs),
    ]
    nodes = sorted({n for _, r in runs for n in r["cpu_cores"]["per_node"]} | set(stages))
    for n in nodes + ["all"]:
        cells = []
        for _, r in runs:
            cores = r["cpu_cores"]["total"] if n == "all" else r["cpu_cores"]["per_node"].get(n)
            cells.append("" if cores is None else f"{_cpu_ms_per_frame(cores, r['rtf']):.1f}")
        own = sum(stages.values()) if n == "all" else stages.get(n)
        lines.append(f"| {n} | {'' if own is None else f'{own:.1f}'} | " + " | ".join(cells) + " |")
    return [
        "",
        "Where one frame's CPU goes in the running graph (`bench_graph.cpu_cores`: each node process's user + "
        "system CPU between its first and last sample, per frame at the run's real-time factor) against the "
        "in-process budget of the same sitting (the pure cores at population 100, `bench_budget.py`); "
        "realtime_pop24 is the realtime row's isolating run:",
        "",
        *lines,
    ]


def docs_block(doc: dict) -> str:
    p = doc["provenance"]
    quiet = (p.get("load") or {}).get("quiet")
    lines = [
        "| figure (320×240 stereo, 30 fps, population 100, recorder on, images not recorded) | measured | goal "
        "| met? | reason (measured) |",
        "|---|---|---|---|---|",
    ]
    for r in rows(doc):
        lines.append(
            f"| {r['figure']} | {r['measured']} | {r['goal']} | {'yes' if r['met'] else 'no'} | {r['reason']} |"
        )
    lines += node_table(doc)
    lines += [
        "",
        overload_line(doc),
        "",
        f"Generated by `.venv/bin/python benchmarks/bench_goals.py` (`make bench` runs it) from "
        f"`benchmarks/results/goals.json`; {provenance_line(doc)}."
        + (
            ""
            if quiet
            else " **Not quiet**: other processes shared the 2 cores, so every figure above is slower "
            "than this machine alone; re-run `make bench` on a quiet machine and commit the JSON."
        ),
    ]
    return "\n".join(lines)


def write_docs(doc: dict) -> None:
    replace_block(README, BLOCK, docs_block(doc))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--full", action="store_true", help="60 s lockstep runs, 150 budget frames")
    ap.add_argument("--lockstep-s", type=float, help="sim seconds of the lockstep run (default 30, --full 60)")
    ap.add_argument("--realtime-s", type=float, default=60.0, help="sim seconds of the realtime run")
    ap.add_argument("--frames", type=int, help="budget frames (default 90, --full 150)")
    ap.add_argument("--out", type=Path, default=RESULT)
    ap.add_argument("--docs-only", action="store_true", help="only the README block from --out")
    ap.add_argument("--no-docs", action="store_true", help="measure and write the JSON only")
    a = ap.parse_args(argv)
    if not a.docs_only:
        with LoadSampler() as load:
            figures = measure(
                a.frames or (150 if a.full else 90), a.lockstep_s or (60.0 if a.full else 30.0), a.realtime_s
            )
        write_result(a.out, figures, load=load, command=sys.argv)
    doc = read_result(a.out)
    doc["figures"]["goals"] = rows(doc)
    for r in doc["figures"]["goals"]:
        print(f"{'MET  ' if r['met'] else 'unmet'} {r['figure']}: {r['measured']} (goal {r['goal']}) {r['reason']}")
    print(overload_line(doc))
    if not a.no_docs:
        write_docs(doc)
        print(f"wrote the goals table into {README}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
