"""Whole-graph figures: real-time factor in both clock modes, image->pose / image->command latency, recorder
throughput and MCAP size per minute with and without images, each node's resident memory over the run, and
in realtime mode what the graph loses (issue #15, item 3), read from the nodes' own /diagnostics counters in
the recording and from the recording itself:

    sim late frames      frames vs-sim published more than one frame period after their wall time
    sim slipped frames   frames' worth of sim time vs-sim dropped to stay on the wall clock (never rendered)
    recognition dropped  stereo pairs vs-recognition skipped (newest frame wins)
    commands missing     frames no /joint_command answered (the servo's missed commands)
    stale stops          commands vs-sim refused as older than command_timeout (applied: q_dot_d = 0)

    .venv/bin/python benchmarks/bench_graph.py                    # E1, 60 s sim per config (about 5 min)
    .venv/bin/python benchmarks/bench_graph.py --duration 600     # the 10-minute memory run
    .venv/bin/python benchmarks/bench_graph.py --configs realtime:off:640x480:400   # the overload case

Each configuration is a real `vs-run e1_step` (vs-sim, vs-recognition, vs-servo, vs-record as processes);
memory is sampled from /proc every second (psutil). Figures are wall-clock and depend on the machine's load;
they are written to benchmarks/results/graph.json (``--out``) with their provenance.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import psutil

ROOT = Path(__file__).resolve().parents[1]
RESULT = ROOT / "benchmarks" / "results" / "graph.json"
VS_RUN = str(Path(sys.executable).parent / "vs-run")
NODES = ("vs-sim", "vs-recognition", "vs-servo", "vs-record")


def diagnostics(mcap: Path) -> dict[str, dict[str, int]]:
    """The newest /diagnostics counters of each node in a recording (published ~1 Hz wall: the last second of
    the run may be missing from them)."""
    from mcap_ros2.reader import read_ros2_messages

    last: dict[str, dict[str, int]] = {}
    for m in read_ros2_messages(str(mcap), topics=["/diagnostics"]):
        for st in m.ros_msg.status:
            last[st.name] = {kv.key: int(kv.value) for kv in st.values if kv.value.lstrip("-").isdigit()}
    return last


def losses(diag: dict[str, dict[str, int]], timing: dict) -> dict:
    """What a run lost, as counts and fractions of the frames vs-sim published."""
    sim, rec = diag.get("vs_sim", {}), diag.get("vs_recognition", {})
    frames = int(timing.get("frames") or sim.get("frames") or 0)
    counts = {
        "sim_late_frames": sim.get("late_frames", 0),
        "sim_slipped_frames": sim.get("slipped_frames", 0),
        "recognition_dropped_frames": rec.get("dropped_frames", 0),
        "commands_missing": int(timing.get("image_to_command_missing_frames") or 0),
    }
    # a frame slipped was never rendered: it counts against the frames that should have been
    due = frames + counts["sim_slipped_frames"]
    out: dict = {"frames_published": frames, "frames_due": due, **counts}
    out["stale_stops"] = sim.get("stale_stops", 0)
    out["recognition_pairs_processed"] = rec.get("pairs_processed")
    out["fractions"] = {k: (v / due if due else None) for k, v in counts.items()}
    # frames never rendered + rendered late + never answered (recognition's drops are among the unanswered):
    # an upper bound of the frames lost anywhere, as a frame may be late and unanswered
    hit = counts["sim_slipped_frames"] + counts["sim_late_frames"] + counts["commands_missing"]
    out["dropped_anywhere_fraction"] = min(1.0, hit / due) if due else None
    out["diagnostics_found"] = sorted(diag)
    return out


COUNTERS = ROOT / "benchmarks" / "ros_counters"  # the sitecustomize harness: callbacks and publishes per process
#: the per-process figures are taken over the frames from this long after frame 0 to this long before the last
WINDOW_SKIP_S, WINDOW_END_S = 2.0, 0.5
PROCESSES = ("vs-sim", "vs-recognition", "vs-servo", "vs-record", "vs-run")


def frame_times(mcap: Path) -> list[int]:
    """Wall times (ns, the recorder's receive times) of the frames of a recording: the first receipt of each
    /stereo/joint_states stamp (one per frame; frame 0 may be sent again while the graph starts)."""
    from mcap.reader import make_reader

    first: dict[bytes, int] = {}
    with open(mcap, "rb") as f:
        for _schema, _channel, message in make_reader(f).iter_messages(topics=["/stereo/joint_states"]):
            key = bytes(message.data[4:12])  # the header's stamp
            first.setdefault(key, message.log_time)
    return sorted(first.values())


def node_figures(counters: Path, mcap: Path, diag: dict[str, list[tuple[int, dict[str, int]]]] | None = None) -> dict:
    """Per process, over the same window of frames: callbacks (``received`` messages, ``timers``, ``services``),
    messages ``published`` and CPU ms (every thread) per frame, from the harness's samples
    (benchmarks/ros_counters) at the sample times that bracket the window; with ``diag`` (a node's /diagnostics
    samples: (log time, counters)), also its pure core's CPU (``core_cpu_us``) over the window its samples give."""
    frames = frame_times(mcap)
    if len(frames) < 30:
        return {}
    t_a, t_b = frames[0] + int(WINDOW_SKIP_S * 1e9), frames[-1] - int(WINDOW_END_S * 1e9)
    rows: dict[str, list[dict]] = {}
    for line in counters.read_text().splitlines():
        r = json.loads(line)
        rows.setdefault(r["argv0"], []).append(r)
    out: dict = {"window_frames": None, "per_process": {}}
    for name in PROCESSES:
        samples = sorted(rows.get(name, []), key=lambda r: r["t_ns"])
        before = [r for r in samples if r["t_ns"] <= t_a]
        upto = [r for r in samples if r["t_ns"] <= t_b]
        if not before or not upto or upto[-1] is before[-1]:
            continue
        a, b = before[-1], upto[-1]
        n = sum(1 for t in frames if a["t_ns"] < t <= b["t_ns"])
        if n < 10:
            continue
        fig = {k: (b[k] - a[k]) / n for k in ("callbacks", "received", "timers", "services", "published") if k in b}
        fig["cpu_ms"] = (b["cpu_s"] - a["cpu_s"]) * 1e3 / n
        fig["frames"] = n
        out["per_process"][name] = fig
    node_of = {"vs-sim": "vs_sim", "vs-recognition": "vs_recognition", "vs-servo": "vs_servo", "vs-record": "vs_record"}
    for proc, node in node_of.items():
        samples = (diag or {}).get(node) or []
        inside = [(t, c) for t, c in samples if t_a <= t <= t_b and "core_cpu_us" in c]
        if proc in out["per_process"] and len(inside) >= 2:
            (t0, c0), (t1, c1) = inside[0], inside[-1]
            n = sum(1 for t in frames if t0 < t <= t1)
            if n >= 10:
                out["per_process"][proc]["core_ms"] = (c1["core_cpu_us"] - c0["core_cpu_us"]) * 1e-3 / n
    per = out["per_process"]
    out["total"] = {
        k: sum(f.get(k, 0.0) for f in per.values()) for k in ("callbacks", "received", "timers", "published", "cpu_ms")
    }
    cores = [f["core_ms"] for f in per.values() if "core_ms" in f]
    if len(cores) == len(node_of):
        out["total"]["core_ms"] = sum(cores)
        out["total"]["outside_core_ms"] = out["total"]["cpu_ms"] - out["total"]["core_ms"]
    return out


def diagnostics_samples(mcap: Path) -> dict[str, list[tuple[int, dict[str, int]]]]:
    """Every /diagnostics status of a recording, per node name: (log time ns, its integer values)."""
    from mcap_ros2.reader import read_ros2_messages

    out: dict[str, list[tuple[int, dict[str, int]]]] = {}
    for m in read_ros2_messages(str(mcap), topics=["/diagnostics"]):
        for st in m.ros_msg.status:
            values = {kv.key: int(kv.value) for kv in st.values if kv.value.lstrip("-").isdigit()}
            out.setdefault(st.name, []).append((m.log_time_ns, values))
    return out


def run(
    mode: str,
    images: str,
    duration: float,
    workdir: Path,
    *,
    size: tuple[int, int] | None = None,
    population: int | None = None,
    vs_run: str | None = None,
    extra_sets: tuple[str, ...] = (),
) -> dict:
    """One ``vs-run e1_step`` (``vs_run``: another checkout's vs-run, e.g. a baseline commit's) under the counting
    harness; its figures. ``images`` "default" leaves the scenario's own record.images."""
    tag = f"{mode}-{images}" + (f"-{size[0]}x{size[1]}" if size else "")
    tag += f"-pop{population}" if population else ""
    out = workdir / tag
    extra = []
    if size:
        extra += [
            "--set",
            f"nodes.sim.params.image_width={size[0]}",
            "--set",
            f"nodes.sim.params.image_height={size[1]}",
        ]
    if population:
        extra += ["--set", f"nodes.recognition.params.population={population}"]
    for kv in extra_sets:
        extra += ["--set", kv]
    cmd = [vs_run or VS_RUN, "e1_step", "--quiet", "--out", str(out), "--set", f"duration={duration}"]
    cmd += ["--set", f"clock_mode={mode}"] + ([] if images == "default" else ["--set", f"record.images={images}"])
    cmd += extra
    counters = workdir / f"{tag}.counters.jsonl"
    env = dict(os.environ, VS_BENCH_COUNTERS=str(counters), PYTHONPATH=str(COUNTERS))
    if vs_run:  # another checkout's Python: the ROS wheels' bootstrap must run again for it
        for k in ("_ROS_WHEELS_BOOTSTRAP_COMPLETE", "LD_LIBRARY_PATH"):
            env.pop(k, None)
    t0 = time.monotonic()
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    rss: dict[str, list[tuple[float, float]]] = {n: [] for n in NODES}
    first: dict[str, tuple[float, float]] = {}  # node -> (s since start, CPU s) of its first sample
    last: dict[str, tuple[float, float]] = {}  # ... and of its newest
    while proc.poll() is None:
        try:
            for k in psutil.Process(proc.pid).children(recursive=True):
                line = " ".join(k.cmdline())
                for n in NODES:
                    if f"/{n} " in line + " " or line.endswith(n):
                        now = time.monotonic() - t0
                        rss[n].append((now, k.memory_info().rss / 2**20))
                        used = sum(k.cpu_times()[:2])  # user + system seconds of the node's process
                        first.setdefault(n, (now, used))
                        last[n] = (now, used)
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
        "size": list(size) if size else [320, 240],
        "population": population or 100,
        "wall_s": round(wall, 1),
        "rtf": t.get("real_time_factor"),
        "sim_s": t.get("sim_duration_s"),
        "image_to_pose_ms": t.get("image_to_pose_ms"),
        "image_to_command_ms": t.get("image_to_command_ms"),
        "missing_pose_frames": t.get("image_to_pose_missing_frames"),
        "mcap_mb": round(mcap.stat().st_size / 1e6, 2),
        "losses": losses(diagnostics(mcap), t),
        "command": cmd,
    }
    own = out / "vs_run.json"  # vs-run's own figures (a checkout that writes them)
    if own.exists():
        vr = json.loads(own.read_text())
        res["vs_run"] = vr
        w = vr.get("while_running") or {}
        if w.get("wall_s"):
            res["rtf_vs_run"] = round(w["sim_s"] / w["wall_s"], 4)
    if counters.exists():
        res["nodes"] = node_figures(counters, mcap, diagnostics_samples(mcap))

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
    res["cpu_cores"] = cpu_cores(first, last)
    return res


def demo(workdir: Path, vs_run: str | None = None) -> dict:
    """What ``make demo`` runs (``vs-run e1_step --mff on``, its defaults), timed by vs-run's own line "reached
    20.0 s of sim time in ... s wall"."""
    cmd = [vs_run or VS_RUN, "e1_step", "--mff", "on", "--out", str(workdir / "demo")]
    env = dict(os.environ)
    if vs_run:
        for k in ("_ROS_WHEELS_BOOTSTRAP_COMPLETE", "LD_LIBRARY_PATH"):
            env.pop(k, None)
    p = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=600)
    m = re.search(r"reached ([0-9.]+) s of sim time in ([0-9.]+) s wall", p.stdout)
    if p.returncode != 0 or m is None:
        raise SystemExit(f"{cmd} failed ({p.returncode}): {p.stdout[-1500:]} {p.stderr[-1500:]}")
    return {"command": cmd, "sim_s": float(m.group(1)), "wall_s": float(m.group(2)), "line": m.group(0)}


def cpu_cores(first: dict[str, tuple[float, float]], last: dict[str, tuple[float, float]]) -> dict:
    """Each node's CPU use in cores (CPU seconds / wall seconds between its first and last sample, each a
    (wall s, CPU s) pair: start-up and shut-down left out), and their sum: how much of the 2 cores the graph
    asked for while it ran."""
    out = {}
    for n, (t_last, used) in last.items():
        t_first, used_first = first[n]
        if t_last - t_first >= 2.0:
            out[n] = round((used - used_first) / (t_last - t_first), 3)
    return {"per_node": out, "total": round(sum(out.values()), 3) if out else None}


def parse_config(cfg: str) -> dict:
    """``mode:images[:WxH[:population]]`` -> run() keyword arguments."""
    parts = cfg.split(":")
    if len(parts) < 2 or len(parts) > 4:
        raise SystemExit(f"--configs entry {cfg!r}: want mode:images[:WxH[:population]]")
    out: dict = {"mode": parts[0], "images": parts[1]}
    if len(parts) > 2 and parts[2]:
        w, h = parts[2].split("x")
        out["size"] = (int(w), int(h))
    if len(parts) > 3:
        out["population"] = int(parts[3])
    return out


def run_configs(configs: list[str], duration: float) -> list[dict]:
    results = []
    with tempfile.TemporaryDirectory(prefix="vs_bench_graph_") as d:
        for cfg in configs:
            kw = parse_config(cfg)
            r = run(kw.pop("mode"), kw.pop("images"), duration, Path(d), **kw)
            r["config"] = cfg
            results.append(r)
            print(json.dumps(r), flush=True)
    return results


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--duration", type=float, default=60.0, help="sim seconds per run")
    ap.add_argument(
        "--configs",
        default="lockstep:off,lockstep:all,realtime:off",
        help="comma list of clock_mode:images[:WxH[:population]]",
    )
    ap.add_argument("--out", type=Path, default=RESULT)
    a = ap.parse_args()
    from vs_interfaces.provenance import LoadSampler, write_result

    print(f"load average before: {os.getloadavg()}", flush=True)
    with LoadSampler() as load:
        results = run_configs(a.configs.split(","), a.duration)
    write_result(a.out, {"duration_s": a.duration, "runs": results}, load=load, command=sys.argv)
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
    print("\n| run | CPU cores used (sum) | per node |")
    print("|---|---|---|")
    for r in results:
        c = r["cpu_cores"]
        print(f"| {r['config']} | {c['total']} | {', '.join(f'{n} {v}' for n, v in c['per_node'].items())} |")
    print("\n| run | frames due | sim late | sim slipped | recognition dropped | commands missing | stale stops |")
    print("|---|---|---|---|---|---|---|")
    for r in results:
        lo = r["losses"]
        print(
            f"| {r['config']} | {lo['frames_due']} | {lo['sim_late_frames']} | {lo['sim_slipped_frames']} | "
            f"{lo['recognition_dropped_frames']} | {lo['commands_missing']} | {lo['stale_stops']} |"
        )
    print(f"\nload average after: {os.getloadavg()} -> {a.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
