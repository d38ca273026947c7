"""Whole-graph figures: real-time factor in both clock modes, image->pose / image->command latency, recorder
throughput and MCAP size per minute with and without images, and each node's resident memory over the run.

    .venv/bin/python benchmarks/bench_graph.py                    # E1 runs of 60 s sim (about 6 min)
    .venv/bin/python benchmarks/bench_graph.py --duration 600     # the 10-minute memory run (realtime)

Each configuration is a real `vs-run e1_step` (vs-sim, vs-recognition, vs-servo, vs-record as processes);
memory is sampled from /proc every second (psutil). Figures are wall-clock and depend on the machine's load.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import psutil

VS_RUN = str(Path(sys.executable).parent / "vs-run")
NODES = ("vs-sim", "vs-recognition", "vs-servo", "vs-record")


def run(mode: str, images: str, duration: float, workdir: Path) -> dict:
    out = workdir / f"{mode}-{images}"
    cmd = [
        VS_RUN,
        "e1_step",
        "--quiet",
        "--out",
        str(out),
        "--set",
        f"duration={duration}",
        "--set",
        f"clock_mode={mode}",
        "--set",
        f"record.images={images}",
    ]
    t0 = time.monotonic()
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    rss: dict[str, list[tuple[float, float]]] = {n: [] for n in NODES}
    while proc.poll() is None:
        try:
            for k in psutil.Process(proc.pid).children(recursive=True):
                line = " ".join(k.cmdline())
                for n in NODES:
                    if f"/{n} " in line + " " or line.endswith(n):
                        rss[n].append((time.monotonic() - t0, k.memory_info().rss / 2**20))
        except psutil.Error:
            pass
        time.sleep(1.0)
    wall = time.monotonic() - t0
    if proc.returncode != 0:
        raise SystemExit(f"{cmd} failed: {proc.communicate()[1][-2000:]}")
    fig = json.loads((out / "analysis" / "run_figures.json").read_text())
    mcap = out / "run.mcap"
    t = fig["timing"]
    res = {
        "mode": mode,
        "images": images,
        "wall_s": round(wall, 1),
        "rtf": t.get("real_time_factor"),
        "sim_s": t.get("sim_duration_s"),
        "image_to_pose_ms": t.get("image_to_pose_ms"),
        "image_to_command_ms": t.get("image_to_command_ms"),
        "missing_pose_frames": t.get("image_to_pose_missing_frames"),
        "mcap_mb": round(mcap.stat().st_size / 1e6, 2),
    }
    rec_wall = t.get("wall_duration_s") or wall
    res["mcap_mb_per_wall_min"] = round(res["mcap_mb"] / rec_wall * 60, 2)
    res["mcap_mb_per_sim_min"] = round(res["mcap_mb"] / (res["sim_s"] or duration) * 60, 2)
    res["rss_mb"] = {}
    for n, samples in rss.items():
        if samples:
            vals = [v for _t, v in samples]
            after = [v for tt, v in samples if tt > 0.25 * wall] or vals
            res["rss_mb"][n] = {
                "first": round(vals[0], 1),
                "at_25pct": round(after[0], 1),
                "end": round(vals[-1], 1),
                "peak": round(max(vals), 1),
            }
    return res


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--duration", type=float, default=60.0, help="sim seconds per run")
    ap.add_argument(
        "--configs", default="lockstep:off,lockstep:all,realtime:off", help="comma list of clock_mode:images"
    )
    a = ap.parse_args()
    print(f"load average before: {os.getloadavg()}", flush=True)
    results = []
    with tempfile.TemporaryDirectory(prefix="vs_bench_graph_") as d:
        for cfg in a.configs.split(","):
            mode, images = cfg.split(":")
            r = run(mode, images, a.duration, Path(d))
            results.append(r)
            print(json.dumps(r), flush=True)
    print()
    print(
        "| clock mode | images recorded | sim s | wall s | RTF | image→pose ms (median/p95/max) | "
        "image→command ms (median/p95/max) | MCAP MB | MB per wall-min | MB per sim-min |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|")
    for r in results:
        ip, ic = r["image_to_pose_ms"] or {}, r["image_to_command_ms"] or {}
        print(
            f"| {r['mode']} | {r['images']} | {r['sim_s']} | {r['wall_s']} | {r['rtf']} | "
            f"{ip.get('median')}/{ip.get('p95')}/{ip.get('max')} | "
            f"{ic.get('median')}/{ic.get('p95')}/{ic.get('max')} | "
            f"{r['mcap_mb']} | {r['mcap_mb_per_wall_min']} | {r['mcap_mb_per_sim_min']} |"
        )
    print()
    print("| run | node | RSS MB first | at 25 % of the run | end | peak |")
    print("|---|---|---|---|---|---|")
    for r in results:
        for n, m in r["rss_mb"].items():
            print(f"| {r['mode']}/{r['images']} | {n} | {m['first']} | {m['at_25pct']} | {m['end']} | {m['peak']} |")
    print(f"\nload average after: {os.getloadavg()}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
