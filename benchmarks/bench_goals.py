"""The performance goals (issue #27), measured: every row by one run of this script, written to
benchmarks/results/goals.json (with provenance) and into README.md's <!-- bench_goals:begin/end --> block, with the
same sitting's figures of a baseline commit beside them.

    .venv/bin/python benchmarks/bench_goals.py                     # measure (~12 min with the baseline)
    .venv/bin/python benchmarks/bench_goals.py --baseline none     # without the baseline (~7 min)
    .venv/bin/python benchmarks/bench_goals.py --docs-only         # the README block from the JSON

Every graph figure is E1 (`vs-run e1_step`: 320x240 stereo, 30 fps, population 100, the recorder on with its
defaults, TF and markers on), the suite's defaults as shipped, each process counted by the benchmark harness
(benchmarks/ros_counters: callbacks, messages and CPU of each process, sampled every 0.5 s) over the frames from
2 s after frame 0 to the end:

    lockstep real-time factor      vs-run's own: sim seconds / wall seconds from the first clock it saw to the duration
    CPU per frame                  every node process and vs-run (its observer), all threads
    callbacks per frame            subscription, timer and service callbacks of all of them
    CPU outside the pure cores     the processes' CPU less what the nodes' pure cores took in the same run (each
                                   node's ``core_cpu_us`` on /diagnostics: render + physics, a GA generation + MFF,
                                   a control step, an MCAP write); the in-process budget (bench_budget, the cores
                                   warm, alone) is recorded beside it
    realtime, 3 runs of 60 s       frames lost anywhere: sim late / slipped, recognition dropped, command missing
    render, GA generation          bench_budget's stages (in-process, thread CPU, E1 tracking)
    image stamp -> command         median / p99 over the lockstep run's frames (publish times in the recording)
    640x480 lockstep RTF           the same graph at 640x480
    make demo                      `vs-run e1_step --mff on`'s own line "reached 20.0 s of sim time in ... s wall"

The baseline (``--baseline COMMIT``, default the commit before issue #27's work): a git worktree of it under
build/baseline-<commit> with its own `make setup`, measured by the same harness in the same sitting (its shipped
defaults: it recorded no images). The machine's speed drifts by tens of percent within minutes here: the load
average before and during, and the CPU model, are in the provenance, and the baseline runs are interleaved with
the current ones (A B A B) so that the ratios hold when the absolute figures drift.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
if str(HERE) not in sys.path:
    sys.path.insert(0, str(HERE))

import bench_budget  # noqa: E402
import bench_graph  # noqa: E402

from vs_interfaces.provenance import LoadSampler, provenance_line, read_result, replace_block, write_result  # noqa: E402

RESULT = ROOT / "benchmarks" / "results" / "goals.json"
README = ROOT / "README.md"
BLOCK = "bench_goals"
PERF_DOC = ROOT / "docs" / "performance.md"
NODES_BLOCK = "bench_goals_nodes"
BASELINE = "0807c2f"  #: main before issue #27's changes
FRAME_MS = 1000.0 / 30.0

GOALS = [  # (key, figure, goal text, test)
    ("rtf", "whole-graph lockstep real-time factor (vs-run's own figure, recorder included)", "≥ 2.0", lambda v: v >= 2.0),  # noqa: E501
    ("cpu_ms", "whole-graph CPU per frame, all node processes and vs-run's observer", "≤ 25 ms", lambda v: v <= 25.0),
    ("callbacks", "executor callbacks per frame, whole graph", "≤ 30", lambda v: v <= 30.0),
    ("outside_ms", "CPU per frame outside the pure cores (DDS, executor, rclpy)", "≤ 6 ms", lambda v: v <= 6.0),
    ("realtime_lost", "`realtime` mode, 60 s, three runs: frames lost anywhere, worst run", "≤ 0.1 %", lambda v: v <= 0.001),  # noqa: E501
    ("render_ms", "one stereo pair rendered by PyBullet, CPU", "≤ 3 ms", lambda v: v <= 3.0),
    ("ga_ms", "one GA generation with the default fitness (rods model), population 100", "≤ 2.5 ms", lambda v: v <= 2.5),  # noqa: E501
    ("latency", "image stamp → command, lockstep, median / p99", "≤ 8 / ≤ 15 ms", lambda v: v[0] <= 8.0 and v[1] <= 15.0),  # noqa: E501
    ("rtf_640", "the same graph at 640×480, lockstep RTF", "≥ 1.0", lambda v: v >= 1.0),
    ("demo_s", "`make demo`: vs-run's \"reached 20.0 s of sim time in … s wall\"", "≤ 13 s", lambda v: v <= 13.0),
]  # fmt: skip


def stage(budget: dict, name: str) -> float:
    return next(float(r["cpu_ms_under_load"]) for r in budget["stages"] if r["stage"] == name)


def baseline_checkout(commit: str) -> Path:
    """A worktree of ``commit`` with its own .venv (made once: `make setup` there)."""
    where = ROOT / "build" / f"baseline-{commit}"
    if not (where / ".venv" / ".stamp-pkg").exists():
        if not where.exists():
            subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach", str(where), commit], check=True)
        env = {k: v for k, v in os.environ.items() if k not in ("_ROS_WHEELS_BOOTSTRAP_COMPLETE", "LD_LIBRARY_PATH")}
        env.pop("VIRTUAL_ENV", None)
        subprocess.run(["make", "setup"], cwd=where, check=True, env=env)
    return where


def budget_of(checkout: Path | None, frames: int, width: int, height: int) -> dict:
    """bench_budget.measure of this checkout, or of another one (its own script, run by its own Python)."""
    if checkout is None:
        return bench_budget.measure(frames, width, height, 100)
    out = Path(tempfile.mkdtemp(prefix="vs_budget_")) / "budget.json"
    env = {k: v for k, v in os.environ.items() if k not in ("_ROS_WHEELS_BOOTSTRAP_COMPLETE", "LD_LIBRARY_PATH")}
    args = ["--frames", str(frames), "--width", str(width), "--height", str(height), "--out", str(out)]
    subprocess.run([str(checkout / ".venv/bin/python"), str(checkout / "benchmarks/bench_budget.py"), *args], check=True,  # noqa: E501
                   env=env, stdout=subprocess.DEVNULL)  # fmt: skip
    return json.loads(out.read_text())["figures"]


def graph_figures(run: dict) -> dict:
    """The goal figures of one graph run."""
    n = run.get("nodes") or {}
    tot = n.get("total", {})
    ic = run.get("image_to_command_ms") or {}
    return {
        "rtf": run.get("rtf_vs_run") or run.get("rtf"),
        "rtf_source": "vs-run" if run.get("rtf_vs_run") else "recording",
        "cpu_ms": tot.get("cpu_ms"),
        "callbacks": tot.get("callbacks"),
        "received": tot.get("received"),
        "published": tot.get("published"),
        "outside_ms": tot.get("outside_core_ms"),
        "core_ms": tot.get("core_ms"),
        "latency": [ic.get("median"), ic.get("p99")],
        "per_process": n.get("per_process", {}),
    }


def measure(lockstep_s: float, realtime_s: float, realtime_runs: int, frames: int, base: Path | None) -> dict:
    work = Path(tempfile.mkdtemp(prefix="vs_bench_goals_"))
    base_run = None if base is None else str(base / ".venv" / "bin" / "vs-run")
    out: dict = {"lockstep_s": lockstep_s, "realtime_s": realtime_s, "budget_frames": frames, "current": {}}
    cur, old = out["current"], {}
    cur["budget"] = budget_of(None, frames, 320, 240)
    cur["budget_640x480"] = budget_of(None, max(30, frames // 3), 640, 480)
    if base is not None:
        old["budget"] = budget_of(base, frames, 320, 240)
    # the lockstep graph, A B A B: the current checkout and the baseline interleaved
    cur["lockstep"], old_lock = [], []
    for i in range(2):
        cur["lockstep"].append(bench_graph.run("lockstep", "default", lockstep_s, work / f"cur{i}"))
        if base_run:
            old_lock.append(bench_graph.run("lockstep", "default", lockstep_s, work / f"base{i}", vs_run=base_run))
    cur["lockstep_640x480"] = bench_graph.run("lockstep", "default", lockstep_s / 2, work / "cur640", size=(640, 480))
    cur["demo"] = bench_graph.demo(work / "demo_cur")
    cur["realtime"] = [
        bench_graph.run("realtime", "default", realtime_s, work / f"rt{i}") for i in range(realtime_runs)
    ]
    if base_run:
        old["lockstep"] = old_lock
        old["demo"] = bench_graph.demo(work / "demo_base", vs_run=base_run)
        old["realtime"] = [bench_graph.run("realtime", "default", realtime_s, work / "rt_base", vs_run=base_run)]
        out["baseline"] = old
    return out


def summary(side: dict) -> dict:
    """The goal values of one side (current or baseline): the lockstep figures the median of its runs."""
    import statistics

    locks = [graph_figures(r) for r in side.get("lockstep", [])]

    def med(key):
        vals = [f[key] for f in locks if f.get(key) is not None]
        return statistics.median(vals) if vals else None

    s: dict = {k: med(k) for k in ("rtf", "cpu_ms", "callbacks", "received", "published", "outside_ms", "core_ms")}
    lat = [f["latency"] for f in locks if None not in f["latency"]]
    s["latency"] = [statistics.median(x[0] for x in lat), statistics.median(x[1] for x in lat)] if lat else None
    rt = [r["losses"]["dropped_anywhere_fraction"] for r in side.get("realtime", [])]
    s["realtime_lost"] = max(rt) if rt else None
    s["realtime_runs"] = [
        {
            k: r["losses"][k]
            for k in (
                "frames_due",
                "sim_late_frames",
                "sim_slipped_frames",
                "recognition_dropped_frames",
                "commands_missing",
                "dropped_anywhere_fraction",
            )
        }  # fmt: skip
        for r in side.get("realtime", [])
    ]
    b = side.get("budget")
    if b:
        s["render_ms"], s["ga_ms"] = stage(b, "render"), stage(b, "GA")
        s["budget_total_ms"] = b["total_cpu_ms_under_load"]
        if s.get("cpu_ms") is not None:
            s["outside_budget_ms"] = s["cpu_ms"] - b["total_cpu_ms_under_load"]  # the issue's own way, for reference
    if side.get("lockstep_640x480"):
        s["rtf_640"] = graph_figures(side["lockstep_640x480"])["rtf"]
    if side.get("demo"):
        s["demo_s"] = side["demo"]["wall_s"]
    per: dict = {}
    for f in locks:
        for proc, v in f["per_process"].items():
            per.setdefault(proc, []).append(v)
    s["per_process"] = {
        proc: {k: statistics.median(r[k] for r in rows if k in r) for k in rows[0] if k != "frames"}
        for proc, rows in per.items()
    }
    return s


def rows(doc: dict) -> list[dict]:
    f = doc["figures"]
    cur = summary(f["current"])
    old = summary(f["baseline"]) if f.get("baseline") else {}
    out = []
    for key, figure, goal, test in GOALS:
        v = cur.get(key)
        out.append(
            {
                "key": key,
                "figure": figure,
                "goal": goal,
                "measured": v,
                "baseline": old.get(key),
                "met": v is not None and bool(test(v)),
            }
        )
    return out


def fmt(key: str, v) -> str:
    if v is None:
        return "n/a"
    if key == "latency":
        return f"{v[0]:.1f} / {v[1]:.1f} ms"
    if key == "realtime_lost":
        return f"{100 * v:.2f} %"
    if key in ("rtf", "rtf_640"):
        return f"{v:.2f}"
    if key == "callbacks":
        return f"{v:.1f}"
    if key == "demo_s":
        return f"{v:.1f} s"
    return f"{v:.1f} ms" if key != "realtime_lost" else str(v)


def node_table(doc: dict) -> list[str]:
    f = doc["figures"]
    cur = summary(f["current"])["per_process"]
    old = summary(f["baseline"])["per_process"] if f.get("baseline") else {}
    lines = [
        "| process | callbacks / frame | messages received / published per frame | CPU ms / frame | of it, pure core |",
        "|---|---|---|---|---|",
    ]
    for proc in bench_graph.PROCESSES:
        c, o = cur.get(proc), old.get(proc)
        if c is None:
            continue

        def cell(k, digits=1, c=c, o=o):
            now = f"{c[k]:.{digits}f}" if k in c else "n/a"
            return f"{o[k]:.{digits}f} → {now}" if o and k in o else now

        msgs = f"{cell('received')} / {cell('published')}"
        core = f"{c['core_ms']:.1f}" if "core_ms" in c else ("observer" if proc == "vs-run" else "n/a")
        lines.append(f"| {proc} | {cell('callbacks')} | {msgs} | {cell('cpu_ms')} | {core} |")
    return lines


def docs_block(doc: dict) -> str:
    """The README's goals table (the per-process table is :func:`nodes_block`, in docs/performance.md)."""
    f = doc["figures"]
    base = bool(f.get("baseline"))
    head = "| figure (E1, 320×240 stereo, 30 fps, population 100, recorder on, TF and markers on) | goal | measured |"
    head += f" baseline {doc['figures'].get('baseline_commit', '')} |" if base else ""
    lines = [head, "|---|---|---|" + ("---|" if base else "")]
    for r in rows(doc):
        line = f"| {r['figure']} | {r['goal']} | {fmt(r['key'], r['measured'])} {'✓' if r['met'] else '✗'} |"
        if base:
            line += f" {fmt(r['key'], r['baseline'])} |"
        lines.append(line)
    lines += [
        "",
        f"Generated by `.venv/bin/python benchmarks/bench_goals.py` from `benchmarks/results/goals.json`; "
        f"{provenance_line(doc)}. Per process: [docs/performance.md](docs/performance.md#the-graph-per-process).",
    ]
    return "\n".join(lines)


def nodes_block(doc: dict) -> str:
    """docs/performance.md's per-process table of the same runs."""
    f = doc["figures"]
    base = bool(f.get("baseline"))
    cur = summary(f["current"])
    lines = [
        "Per process, the lockstep runs' median" + (" (baseline, then now):" if base else ":"),
        "",
        *node_table(doc),
        "",
        f"The pure cores took {cur.get('core_ms') or 0:.1f} ms of the graph's {cur.get('cpu_ms') or 0:.1f} ms per frame "  # noqa: E501
        f"in the run; alone and warm (bench_budget) the same cores take {cur.get('budget_total_ms') or 0:.1f} ms.",
        "",
        f"Generated by `.venv/bin/python benchmarks/bench_goals.py` from `benchmarks/results/goals.json`; "
        f"{provenance_line(doc)}.",
    ]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--baseline", default=BASELINE, help=f"commit to measure beside (default {BASELINE}; none: skip)")
    ap.add_argument("--lockstep-s", type=float, default=30.0)
    ap.add_argument("--realtime-s", type=float, default=60.0)
    ap.add_argument("--realtime-runs", type=int, default=3)
    ap.add_argument("--frames", type=int, default=90, help="frames of the in-process budget")
    ap.add_argument("--out", type=Path, default=RESULT)
    ap.add_argument("--docs-only", action="store_true")
    ap.add_argument("--no-docs", action="store_true")
    a = ap.parse_args(argv)
    if not a.docs_only:
        base = None if a.baseline == "none" else baseline_checkout(a.baseline)
        with LoadSampler() as load:
            figures = measure(a.lockstep_s, a.realtime_s, a.realtime_runs, a.frames, base)
        if base is not None:
            figures["baseline_commit"] = a.baseline
        write_result(a.out, figures, load=load, command=sys.argv)
    doc = read_result(a.out)
    for r in rows(doc):
        print(f"{'MET  ' if r['met'] else 'unmet'} {r['figure']}: {fmt(r['key'], r['measured'])} (goal {r['goal']}; "
              f"baseline {fmt(r['key'], r['baseline'])})")  # fmt: skip
    if not a.no_docs:
        replace_block(README, BLOCK, docs_block(doc))
        replace_block(PERF_DOC, NODES_BLOCK, nodes_block(doc))
        print(f"wrote the goals table into {README} and the per-process table into {PERF_DOC}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
