"""Soak: a long realtime run of E2 (the sinusoidal goal, repeating every period), sampled every minute.

    .venv/bin/python benchmarks/bench_soak.py                         # 60 min -> benchmarks/results/soak.json
    .venv/bin/python benchmarks/bench_soak.py --minutes 10 --period 30 --out benchmarks/results/soak_10min.json \
        --block soak_10min                                            # the 10-minute version, its own block
    .venv/bin/python benchmarks/bench_soak.py --docs-only             # the docs/RELIABILITY.md block from the JSON

One real `vs-run e2_dynamic --set clock_mode=realtime` with the suite's defaults (every image recorded). While it
runs, every ``--period`` seconds of wall time: each node process's resident memory (psutil) and the recording's
size. After it, from the recording at the same wall times (MCAP log time is the recorder's receive time, wall
clock): every node's newest /diagnostics counters and the newest /clock, so the clock drift (sim seconds elapsed
less wall seconds elapsed since the first sample) and the frames lost so far are known per minute. Goals (issue
#31): resident memory flat within 5 % after the first minute, at most 0.1 % of the frames lost, no counter that
goes down (a reset) or below zero (an overflow).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from bisect import bisect_right
from pathlib import Path

import psutil

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
if str(HERE) not in sys.path:
    sys.path.insert(0, str(HERE))

import bench_graph  # noqa: E402

from vs_interfaces.provenance import LoadSampler, generated_by, read_result, replace_block, write_result  # noqa: E402

RESULT = ROOT / "benchmarks" / "results" / "soak.json"
DOC = ROOT / "docs" / "RELIABILITY.md"
VS_RUN = str(Path(sys.executable).parent / "vs-run")
PROCS = (*bench_graph.NODES, "vs-run")
RSS_FLAT = 0.05  #: resident memory within 5 % of its value after the first minute
LOST_MAX = 0.001  #: at most 0.1 % of the frames lost


def sample_processes(root_pid: int) -> dict[str, float]:
    """Resident memory [MiB] of vs-run and each of its node processes, by executable name."""
    out: dict[str, float] = {}
    try:
        root = psutil.Process(root_pid)
        for p in [root, *root.children(recursive=True)]:
            line = " ".join(p.cmdline())
            for n in PROCS:
                if n not in out and (f"/{n} " in line + " " or line.endswith(n)):
                    out[n] = p.memory_info().rss / 2**20
    except psutil.Error:
        pass
    return out


def recording_series(mcap: Path) -> tuple[dict[str, list[tuple[int, dict[str, int]]]], list[tuple[int, int]]]:
    """The recording's /diagnostics per node and its /clock as (log time ns, sim time ns), in log-time order."""
    from mcap_ros2.reader import read_ros2_messages

    diag: dict[str, list[tuple[int, dict[str, int]]]] = {}
    clock: list[tuple[int, int]] = []
    for m in read_ros2_messages(str(mcap), topics=["/diagnostics", "/clock"]):
        if m.channel.topic == "/clock":
            c = m.ros_msg.clock
            clock.append((m.log_time_ns, c.sec * 1_000_000_000 + c.nanosec))
            continue
        for st in m.ros_msg.status:
            values = {kv.key: int(kv.value) for kv in st.values if kv.value.lstrip("-").isdigit()}
            diag.setdefault(st.name, []).append((m.log_time_ns, values))
    for rows in diag.values():
        rows.sort(key=lambda r: r[0])
    clock.sort()
    return diag, clock


def newest_at(rows: list[tuple[int, dict]], t_ns: int) -> dict | None:
    """The newest row at or before ``t_ns``."""
    i = bisect_right([r[0] for r in rows], t_ns)
    return rows[i - 1][1] if i else None


def frames_lost(counters: dict[str, dict[str, int]]) -> dict:
    """Frames lost so far by the nodes' own counters: sim late or slipped, stereo pairs recognition dropped; as a
    fraction of the frames due (published + slipped). (Frames no command answered are counted from the whole
    recording at the end: ``final_losses``.)"""
    sim, rec = counters.get("vs_sim", {}), counters.get("vs_recognition", {})
    late, slipped = sim.get("late_frames", 0), sim.get("slipped_frames", 0)
    dropped = rec.get("dropped_frames", 0)
    due = sim.get("frames", 0) + slipped
    return {
        "frames_due": due,
        "late": late,
        "slipped": slipped,
        "recognition_dropped": dropped,
        "lost_fraction": (min(1.0, (late + slipped + dropped) / due) if due else None),
    }


def rows_of(samples: list[dict], diag: dict, clock: list[tuple[int, int]]) -> list[dict]:
    """One row per live sample: its memory and file size, and the recording's counters and clock at its time."""
    rows = []
    t0_wall = sim0 = None
    for s in samples:
        t = s["wall_ns"]
        counters = {n: c for n, rs in diag.items() if (c := newest_at(rs, t)) is not None}
        i = bisect_right([c[0] for c in clock], t)
        sim = clock[i - 1][1] if i else None
        drift = None
        if sim is not None:
            if t0_wall is None:
                t0_wall, sim0 = t, sim
            drift = ((sim - sim0) - (t - t0_wall)) / 1e9
        rows.append({**s, "sim_s": None if sim is None else sim / 1e9, "drift_s": drift,
                     "counters": counters, "lost": frames_lost(counters)})  # fmt: skip
    return rows


def _slope(pts: list[tuple[float, float]]) -> float:
    """Least-squares slope of (x, y) points."""
    n = len(pts)
    mx, my = sum(p[0] for p in pts) / n, sum(p[1] for p in pts) / n
    sxx = sum((p[0] - mx) ** 2 for p in pts)
    return sum((p[0] - mx) * (p[1] - my) for p in pts) / sxx if sxx else 0.0


STEAL_BUSY_S = 2.0  #: a sample interval in which the hypervisor took at least this much CPU from the guest


def steal_split(rows: list[dict]) -> dict:
    """Frames the sim rendered late or slipped, per sample interval, split by the hypervisor's steal time in it
    (below / at least ``STEAL_BUSY_S``): whether the losses come with the VM losing its CPU."""
    out = {k: {"intervals": 0, "late_or_slipped": 0, "steal_s": 0.0} for k in ("quiet", "stolen")}
    for a, b in zip(rows, rows[1:]):
        if a.get("cpu_steal_s") is None or b.get("cpu_steal_s") is None:
            continue
        steal = b["cpu_steal_s"] - a["cpu_steal_s"]
        lost = (b["lost"]["late"] + b["lost"]["slipped"]) - (a["lost"]["late"] + a["lost"]["slipped"])
        o = out["stolen" if steal >= STEAL_BUSY_S else "quiet"]
        o["intervals"] += 1
        o["late_or_slipped"] += lost
        o["steal_s"] = round(o["steal_s"] + steal, 2)
    return out


def judge(rows: list[dict], period_s: float, final: dict) -> dict:
    """The soak's figures and goals from its rows and the whole recording's losses (``bench_graph.losses``).
    Judged: the rows while every node process runs (vs-run's analysis after the run is reported beside)."""
    after_run = [r for r in rows if not all(n in r["rss_mb"] for n in bench_graph.NODES)]
    rows = [r for r in rows if all(n in r["rss_mb"] for n in bench_graph.NODES)]
    after = [r for r in rows if r["t_s"] >= 60.0 - 0.5 * period_s]  # the first minute is start-up
    rss: dict[str, dict] = {}
    for n in PROCS:
        vals = [r["rss_mb"][n] for r in after if n in r["rss_mb"]]
        if len(vals) >= 2:
            ref = vals[0]
            rss[n] = {
                "at_1min": round(ref, 1),
                "end": round(vals[-1], 1),
                "max_dev": max(abs(v / ref - 1) for v in vals),
            }
    resets: list[str] = []
    negative: list[str] = []
    peak = 0
    last: dict[str, dict[str, int]] = {}
    for r in rows:
        for node, c in r["counters"].items():
            for k, v in c.items():
                peak = max(peak, v)
                if v < 0:
                    negative.append(f"{node}.{k}={v} at {r['t_s']:.0f} s")
                before = last.get(node, {}).get(k)
                if before is not None and v < before:
                    resets.append(f"{node}.{k}: {before} -> {v} at {r['t_s']:.0f} s")
            last[node] = dict(c)
    lost = final
    sizes = [(r["t_s"], r["mcap_mb"]) for r in after if r.get("mcap_mb") is not None]
    mb_per_min = (sizes[-1][1] - sizes[0][1]) / (sizes[-1][0] - sizes[0][0]) * 60 if len(sizes) >= 2 else None
    drifts = [r["drift_s"] for r in rows if r["drift_s"] is not None]
    out = {
        "samples": len(rows),
        "rss": rss,
        "rss_max_dev": max((v["max_dev"] for v in rss.values()), default=None),
        "mcap_mb_end": rows[-1].get("mcap_mb") if rows else None,
        "mcap_mb_per_min": mb_per_min,
        "lost": lost,
        "drift_s_end": drifts[-1] if drifts else None,
        "drift_s_max_abs": max((abs(d) for d in drifts), default=None),
        "counter_resets": resets,
        "counter_negative": negative,
        "counter_peak": peak,
        # vs-run analysing the recording after the graph stopped (sampled, so a lower bound of its peak)
        "analysis_rss_mb": max((r["rss_mb"].get("vs-run", 0.0) for r in after_run if r["t_s"] > 0), default=None),
    }
    for n, r in rss.items():  # the trend beside the deviation: a sawtooth about a level is not a leak
        pts = [(x["t_s"], x["rss_mb"][n]) for x in after if n in x["rss_mb"]]
        r["trend_mib_per_h"] = round(_slope(pts) * 3600, 2) if len(pts) >= 3 else None
    out["by_steal"] = steal_split(rows)
    out["goals"] = {
        "rss_flat": out["rss_max_dev"] is not None and out["rss_max_dev"] <= RSS_FLAT,
        "frames_lost": lost.get("dropped_anywhere_fraction") is not None
        and lost["dropped_anywhere_fraction"] <= LOST_MAX,
        "no_counter_reset_or_overflow": not resets and not negative,
    }
    return out


def measure(minutes: float, period_s: float, sets: list[str], workdir: Path) -> dict:
    out = workdir / "run"
    cmd = [VS_RUN, "e2_dynamic", "--quiet", "--out", str(out), "--set", f"duration={minutes * 60:g}"]
    cmd += ["--set", "clock_mode=realtime"]
    for kv in sets:
        cmd += ["--set", kv]
    log = (workdir / "vs_run.log").open("w")
    t0 = time.monotonic()
    proc = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT, env=dict(os.environ))
    samples: list[dict] = []
    mcap = out / "run.mcap"
    next_t = 0.0
    while proc.poll() is None:
        now = time.monotonic() - t0
        if now >= next_t:
            samples.append({
                "t_s": round(now, 1),
                "wall_ns": time.time_ns(),
                "rss_mb": sample_processes(proc.pid),
                "mcap_mb": round(mcap.stat().st_size / 1e6, 2) if mcap.exists() else None,
                # CPU time the hypervisor gave other guests (cumulative, all cores): a stalled sim beside it
                "cpu_steal_s": round(psutil.cpu_times().steal, 2),
            })  # fmt: skip
            next_t += period_s
        time.sleep(min(1.0, max(0.05, next_t - (time.monotonic() - t0))))
    log.close()
    if proc.returncode != 0:
        raise SystemExit(f"{cmd} failed ({proc.returncode}): see {workdir / 'vs_run.log'}")
    samples = [s for s in samples if s["rss_mb"]]  # before the nodes started, or after they stopped
    diag, clock = recording_series(mcap)
    rows = rows_of(samples, diag, clock)
    timing = json.loads((out / "analysis" / "run_figures.json").read_text()).get("timing", {})
    final = bench_graph.losses(bench_graph.diagnostics(mcap), timing)
    return {
        "minutes": minutes,
        "period_s": period_s,
        "command": cmd,
        "rows": rows,
        "summary": judge(rows, period_s, final),
        "final_losses": final,
        "mcap_mb": round(mcap.stat().st_size / 1e6, 1),
    }


def docs_block(doc: dict) -> str:
    f = doc["figures"]
    s = judge(f["rows"], f["period_s"], f.get("final_losses") or f["summary"]["lost"])  # from the raw rows
    lost = s["lost"]
    g = s["goals"]

    def mark(ok):
        return "✓" if ok else "✗"

    lines = [
        "| figure | goal | measured |",
        "|---|---|---|",
        f"| resident memory after the first minute, largest deviation from it, any process | ≤ 5 % "
        f"| {100 * (s['rss_max_dev'] or 0):.1f} % {mark(g['rss_flat'])} |",
        f"| frames lost (sim late or slipped, or no command), of {lost.get('frames_due', 0)} due | ≤ 0.1 % "
        f"| {100 * (lost.get('dropped_anywhere_fraction') or 0):.3f} % {mark(g['frames_lost'])} |",
        f"| counters that went down or below zero (largest value {s['counter_peak']}) | none "
        f"| {len(s['counter_resets']) + len(s['counter_negative'])} {mark(g['no_counter_reset_or_overflow'])} |",
        f"| clock drift, sim less wall since the first sample: at the end / largest | — "
        f"| {s['drift_s_end'] or 0:+.3f} s / {s['drift_s_max_abs'] or 0:.3f} s |",
        f"| recording size at the last sample, growth after the first minute | — "
        f"| {s['mcap_mb_end'] or 0:.0f} MB, {s['mcap_mb_per_min'] or 0:.0f} MB/min |",
        f"| vs-run's resident memory while it analyses the recording after the run (sampled) | — "
        f"| {s['analysis_rss_mb'] or 0:.0f} MiB |",
        "",
        "| process | resident MiB after 1 min | at the end | largest deviation | trend [MiB/h] |",
        "|---|---|---|---|---|",
    ]
    for n, r in s["rss"].items():
        trend = "—" if r.get("trend_mib_per_h") is None else f"{r['trend_mib_per_h']:+.1f}"
        lines.append(f"| {n} | {r['at_1min']:.1f} | {r['end']:.1f} | {100 * r['max_dev']:.1f} % | {trend} |")
    q, b = s["by_steal"]["quiet"], s["by_steal"]["stolen"]
    if q["intervals"] + b["intervals"]:
        lines += [
            "",
            f"Frames the sim rendered late or slipped, by the hypervisor's steal time in each {f['period_s']:g}-s "
            f"interval: {q['late_or_slipped']} in the {q['intervals']} intervals with less than {STEAL_BUSY_S:g} s "
            f"stolen ({q['steal_s']:.0f} s in all), {b['late_or_slipped']} in the {b['intervals']} with more "
            f"({b['steal_s']:.0f} s in all).",
        ]
    lines += [
        "",
        f"`vs-run e2_dynamic`, realtime, {f['minutes']:g} min, sampled every {f['period_s']:g} s "
        f"({s['samples']} samples). "
        + generated_by("benchmarks/bench_soak.py", doc.get("_path", "benchmarks/results/soak.json"), doc),
    ]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--minutes", type=float, default=60.0)
    ap.add_argument("--period", type=float, default=60.0, help="wall seconds between samples")
    ap.add_argument("--set", action="append", default=[], help="a vs-run --set override")
    ap.add_argument("--out", type=Path, default=RESULT)
    ap.add_argument("--workdir", type=Path, default=None, help="where the run goes (default: a temp dir)")
    ap.add_argument("--docs-only", action="store_true")
    ap.add_argument("--no-docs", action="store_true")
    ap.add_argument("--block", default="soak", help="the generated block of docs/RELIABILITY.md it fills")
    args = ap.parse_args(argv)
    if not args.docs_only:
        work = args.workdir or Path(tempfile.mkdtemp(prefix="vs_soak_"))
        work.mkdir(parents=True, exist_ok=True)
        with LoadSampler() as load:
            figures = measure(args.minutes, args.period, args.set, work)
        write_result(args.out, figures, load=load, command=sys.argv)
    doc = read_result(args.out)
    doc["_path"] = (
        str(args.out.resolve().relative_to(ROOT)) if args.out.resolve().is_relative_to(ROOT) else str(args.out)
    )
    block = docs_block(doc)
    if not args.no_docs:
        replace_block(DOC, args.block, block)
    print(block)
    f = doc["figures"]
    goals = judge(f["rows"], f["period_s"], f.get("final_losses") or f["summary"]["lost"])["goals"]
    return 0 if all(goals.values()) else 1


if __name__ == "__main__":
    raise SystemExit(main())
