"""Resident memory of a process that samples topics the way vs-run's observer does, per rclpy executor.

The observer (``vs_bringup.run.Observer``) takes each subscription's newest message every ``SAMPLE_PERIOD_S``
with a few ``spin_once(0)``, while three depth-1 topics arrive at 30 Hz each. One process here does the same
for ``--seconds`` with each executor in turn (``events``: rclpy.experimental.EventsExecutor, ``single``:
SingleThreadedExecutor), one topic publisher thread beside it, and samples its RSS every 10 s. An executor that
queues an event per arrival and is drained more slowly than they come grows; a wait set holds each ready
subscription once, whatever arrived.

    .venv/bin/python benchmarks/bench_executor_backlog.py      # -> benchmarks/results/executor_backlog.json
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
RESULT = ROOT / "benchmarks" / "results" / "executor_backlog.json"
TOPICS, RATE_HZ = 3, 30.0


def sampler(kind: str, seconds: float, period: float, spins: int) -> None:
    import threading

    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from std_msgs.msg import Header

    rclpy.init()
    pub_node, sub_node = rclpy.create_node("backlog_pub"), rclpy.create_node("backlog_sub")
    q = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE)
    pubs = [pub_node.create_publisher(Header, f"/backlog_{i}", q) for i in range(TOPICS)]
    taken = [0]
    for i in range(TOPICS):
        sub_node.create_subscription(Header, f"/backlog_{i}", lambda _m: taken.__setitem__(0, taken[0] + 1), q)
    if kind == "events":
        from rclpy.experimental import EventsExecutor

        ex = EventsExecutor()
    else:
        ex = SingleThreadedExecutor()
    ex.add_node(sub_node)
    stop = threading.Event()

    def publish() -> None:
        m = Header()
        while not stop.is_set():
            for p in pubs:
                p.publish(m)
            time.sleep(1.0 / RATE_HZ)

    threading.Thread(target=publish, daemon=True).start()

    def rss_mib() -> float:
        with open("/proc/self/statm") as f:
            return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 2**20

    rows, t0, nxt = [], time.monotonic(), 0.0
    while (t := time.monotonic() - t0) < seconds:
        for _ in range(spins):
            ex.spin_once(timeout_sec=0.0)
        time.sleep(period)
        if t >= nxt:
            rows.append({"t_s": round(t, 1), "rss_mib": round(rss_mib(), 3), "callbacks": taken[0]})
            nxt += 10.0
    stop.set()
    print(json.dumps(rows))


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seconds", type=float, default=120.0)
    ap.add_argument("--sampler", choices=("events", "single"), help=argparse.SUPPRESS)
    ap.add_argument("--out", type=Path, default=RESULT)
    args = ap.parse_args()
    from vs_bringup.run import SAMPLE_PERIOD_S

    spins = TOPICS + 2  # as Observer._take_newest: one per subscription (and the recorder's report), one more
    if args.sampler:
        sampler(args.sampler, args.seconds, SAMPLE_PERIOD_S, spins)
        return 0
    from vs_interfaces.provenance import LoadSampler, write_result

    figures: dict = {"seconds": args.seconds, "topics": TOPICS, "rate_hz": RATE_HZ, "sample_period_s": SAMPLE_PERIOD_S}
    with LoadSampler() as load:
        for kind in ("events", "single"):
            out = subprocess.run(
                [sys.executable, __file__, "--sampler", kind, "--seconds", str(args.seconds)],
                check=True,
                capture_output=True,
                text=True,
                env={**os.environ, "ROS_DOMAIN_ID": "77"},
            ).stdout
            rows = json.loads(out.strip().splitlines()[-1])
            after = [r for r in rows if r["t_s"] >= 10.0]  # the first 10 s: start-up allocations
            slope = (after[-1]["rss_mib"] - after[0]["rss_mib"]) / (after[-1]["t_s"] - after[0]["t_s"]) * 60.0
            figures[kind] = {"rows": rows, "rss_growth_mib_per_min": round(slope, 4)}
            print(f"{kind}: RSS {after[0]['rss_mib']:.2f} -> {after[-1]['rss_mib']:.2f} MiB, {slope:+.3f} MiB/min")
    write_result(args.out, figures, load=load, command=["benchmarks/bench_executor_backlog.py", *sys.argv[1:]])
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
