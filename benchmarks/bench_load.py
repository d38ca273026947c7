"""Load: frames arriving faster than recognition can serve them (issue #9, part 3).

vs-sim in realtime (frames paced to the wall clock), vs-recognition, vs-servo, over the suite's graph. The
recogniser serves the newest stereo pair and counts the skipped ones (PoseEstimate.dropped_frames). The
script prints: frames offered, estimates served, dropped frames, processing latency (arrival -> published,
p50/p95/max), the age of each estimate when it reached the servo's answer, the servo's non-zero commands
older than its estimate_timeout (must be 0), and the resident memory of each node at the start and the
end (sampled every 5 s).

    .venv/bin/python benchmarks/bench_load.py                                  # 60 s, 640x480 @ 60 fps, pop 400
    .venv/bin/python benchmarks/bench_load.py --duration 600                   # the 10-minute memory soak
    .venv/bin/python benchmarks/bench_load.py --width 320 --height 240 --fps 30 --population 100

Numbers depend on the machine's load (a 2-core machine shared with others); they are measured, not asserted.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import psutil
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Image, JointState

from vs_interfaces.contract import TOPICS, qos
from vs_interfaces.conversions import stamp_to_ns
from vs_interfaces.msg import PoseEstimate, ServoStatus
from vs_testing import RosGraph


def pct(a, q):
    return float(np.percentile(a, q)) if len(a) else float("nan")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--duration", type=float, default=60.0, help="wall seconds of measurement")
    ap.add_argument("--width", type=int, default=640)
    ap.add_argument("--height", type=int, default=480)
    ap.add_argument("--fps", type=float, default=60.0)
    ap.add_argument("--population", type=int, default=400)
    a = ap.parse_args()
    with RosGraph() as g:
        est: list[tuple[float, PoseEstimate]] = []
        cmds: list[tuple[int, int, float]] = []  # (stamp, sim clock at receipt, |q̇_d|max)
        frames = []
        clock = [0]
        g.node.create_subscription(
            Clock, TOPICS.clock, lambda m: clock.__setitem__(0, stamp_to_ns(m.clock)), qos("clock")
        )
        g.node.create_subscription(
            PoseEstimate, TOPICS.pose_estimate, lambda m: est.append((time.monotonic(), m)), qos("state")
        )
        g.node.create_subscription(
            Image,
            TOPICS.left_info.replace("camera_info", "image_raw"),
            lambda m: frames.append(stamp_to_ns(m.header.stamp)),
            qos("sensor_latest"),
        )
        g.node.create_subscription(
            JointState,
            TOPICS.joint_command,
            lambda m: cmds.append(
                (stamp_to_ns(m.header.stamp), clock[0], float(np.abs(m.velocity).max()) if len(m.velocity) else 0.0)
            ),
            qos("command"),
        )
        status: list[ServoStatus] = []
        g.node.create_subscription(ServoStatus, TOPICS.servo_status, status.append, qos("state"))
        physics = 1200.0 if 1200.0 % a.fps == 0 else a.fps * 20
        g.start_node(
            "vs-sim",
            params={
                "clock_mode": "realtime",
                "camera_fps": a.fps,
                "image_width": a.width,
                "image_height": a.height,
                "physics_rate": physics,
                "joint_state_rate": 120.0 if physics % 120 == 0 else a.fps * 2,
            },
            name="sim",
        )
        g.start_node("vs-recognition", params={"population": a.population}, name="rec")
        g.start_node("vs-servo", params={"goal_mode": "constant"}, name="servo")
        g.wait_for(TOPICS.pose_estimate, PoseEstimate, timeout=180)
        procs = {n: psutil.Process(p.proc.pid) for n, p in g.nodes.items()}
        est.clear(), cmds.clear(), frames.clear(), status.clear()
        mem: dict[str, list[float]] = {n: [] for n in procs}
        t0 = time.monotonic()
        next_mem = t0
        while time.monotonic() - t0 < a.duration:
            if time.monotonic() >= next_mem:
                for n, p in procs.items():
                    mem[n].append(sum(c.memory_info().rss for c in [p] + p.children(recursive=True)) / 1e6)
                next_mem += 5.0
            g.spin_for(0.2)
        wall = time.monotonic() - t0
        msgs = [m for _, m in est]
        pt = np.array([m.processing_time for m in msgs]) * 1e3
        dropped = int(sum(m.dropped_frames for m in msgs))
        timeout = 0.2  # vs-servo's estimate_timeout default
        moving = [(s, c) for s, c, v in cmds if v > 0.0]
        ages = np.array([(c - s) * 1e-9 for s, c in moving]) if moving else np.array([])
        too_old = int(np.sum(ages > timeout + 1.0 / a.fps))  # one frame of slack: the clock we saw is later
        states = np.array([m.state for m in status])
        print(f"load: {a.width}x{a.height} @ {a.fps:g} fps, population {a.population}, {wall:.0f} s wall")
        print(
            f"  frames offered {len(frames)} ({len(frames) / wall:.1f}/s), estimates {len(msgs)} "
            f"({len(msgs) / wall:.1f}/s), dropped_frames total {dropped}"
        )
        print(
            f"  processing latency ms: p50 {pct(pt, 50):.1f}  p95 {pct(pt, 95):.1f}  "
            f"max {pt.max() if len(pt) else 0:.1f}"
        )
        if len(ages):
            print(
                f"  age of the estimate behind each moving command (sim s): p50 {pct(ages, 50):.3f} "
                f"p95 {pct(ages, 95):.3f} max {ages.max():.3f}; older than estimate_timeout: {too_old}"
            )
        if len(states):
            print(
                "  servo states: "
                + ", ".join(
                    f"{n} {np.mean(states == k):.2f}"
                    for k, n in ((0, "TRACKING"), (1, "HOLDING"), (2, "LIMIT"), (4, "WAITING"))
                )
            )
        for n, m in mem.items():
            print(f"  RSS {n}: start {m[0]:.0f} MB, end {m[-1]:.0f} MB, max {max(m):.0f} MB ({len(m)} samples)")


if __name__ == "__main__":
    main()
