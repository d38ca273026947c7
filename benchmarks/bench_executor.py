"""CPU per delivered message for rclpy's executors, at the recorder's entity count and message rate.

One publisher process sends ``--topics`` topics (sensor_msgs/JointState of the arm, ~200 B of CDR) at ``--rate``
messages per second in all; one subscriber process subscribes to every topic (raw CDR, as vs-record does, or
deserialized, as the other nodes do) and spins ``--executor`` (``single``: rclpy's SingleThreadedExecutor,
``events``: rclpy.experimental.EventsExecutor) for ``--seconds``. The subscriber's process CPU (user + system,
getrusage) from its first to its last message, divided by the messages it received, is the figure. Each
executor x delivery pairing runs ``--repeats`` times, interleaved (A B A B ...), each in its own ROS domain.

    .venv/bin/python benchmarks/bench_executor.py              # -> benchmarks/results/bench_executor.json
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
RESULT = ROOT / "benchmarks" / "results" / "bench_executor.json"


def _cpu_s() -> float:
    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime


def publisher(topics: int, rate: float, seconds: float) -> None:
    import rclpy
    from sensor_msgs.msg import JointState

    from vs_interfaces.contract import JOINT_NAMES, qos

    rclpy.init()
    node = rclpy.create_node("bench_executor_pub")
    pubs = [node.create_publisher(JointState, f"/bench/t{i}", qos("state")) for i in range(topics)]
    deadline = time.monotonic() + 30.0
    while any(p.get_subscription_count() == 0 for p in pubs) and time.monotonic() < deadline:
        time.sleep(0.05)
    time.sleep(0.5)
    msg = JointState(name=list(JOINT_NAMES), position=[0.1] * 7, velocity=[0.0] * 7, effort=[1.0] * 7)
    period = topics / rate  # one message on every topic per burst, as a frame's burst of a graph
    t0 = time.monotonic()
    k = 0
    while time.monotonic() - t0 < seconds:
        for p in pubs:
            p.publish(msg)
        k += 1
        sleep = t0 + k * period - time.monotonic()
        if sleep > 0:
            time.sleep(sleep)
    time.sleep(0.5)
    node.destroy_node()
    rclpy.shutdown()


def subscriber(executor: str, raw: bool, topics: int, seconds: float) -> dict:
    import rclpy
    from sensor_msgs.msg import JointState

    from vs_interfaces.contract import qos

    rclpy.init()
    node = rclpy.create_node("bench_executor_sub")
    if executor == "events":
        from rclpy.experimental import EventsExecutor

        ex = EventsExecutor()
    else:
        from rclpy.executors import SingleThreadedExecutor

        ex = SingleThreadedExecutor()
    ex.add_node(node)
    seen = {"n": 0, "first": None, "first_cpu": None, "last": None, "last_cpu": None}

    def cb(_msg) -> None:
        now = time.monotonic()
        if seen["first"] is None:
            seen["first"], seen["first_cpu"] = now, _cpu_s()
        seen["n"] += 1
        seen["last"] = now
        if seen["n"] % 64 == 0:
            seen["last_cpu"] = _cpu_s()
            seen["last_n"] = seen["n"]

    for i in range(topics):
        node.create_subscription(JointState, f"/bench/t{i}", cb, qos("state"), raw=raw)
    end = time.monotonic() + seconds + 30.0
    while time.monotonic() < end:
        ex.spin_once(timeout_sec=0.5)
        if seen["last"] is not None and time.monotonic() - seen["last"] > 1.0:
            break
    n = seen.get("last_n", 0) - 0
    out = {"executor": executor, "raw": raw, "messages": seen["n"]}
    if n and seen["first_cpu"] is not None and seen["last_cpu"] is not None:
        out["cpu_us_per_message"] = (seen["last_cpu"] - seen["first_cpu"]) / max(1, n - 1) * 1e6
        out["wall_s"] = seen["last"] - seen["first"]
    node.destroy_node()
    rclpy.shutdown()
    return out


def pair(executor: str, raw: bool, topics: int, rate: float, seconds: float, domain: int) -> dict:
    from vs_interfaces.runtime import dds_environment

    env = dds_environment()
    env["ROS_DOMAIN_ID"] = str(domain)
    env.setdefault("ROS_LOG_DIR", "/tmp/vs_bench_executor_log")
    base = [sys.executable, __file__, "--topics", str(topics), "--rate", str(rate), "--seconds", str(seconds)]
    sub = subprocess.Popen(
        base + ["--role", "sub", "--executor", executor] + (["--raw"] if raw else []),
        env=env,
        stdout=subprocess.PIPE,
        text=True,
    )
    pub = subprocess.Popen(base + ["--role", "pub"], env=env)
    out, _ = sub.communicate(timeout=seconds + 90)
    pub.wait(timeout=30)
    return json.loads(out.strip().splitlines()[-1])


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--role", choices=("bench", "pub", "sub"), default="bench")
    ap.add_argument("--executor", choices=("single", "events"), default="events")
    ap.add_argument("--raw", action="store_true")
    ap.add_argument("--topics", type=int, default=20, help="subscriptions (vs-record records about 20 topics)")
    ap.add_argument("--rate", type=float, default=1500.0, help="messages per second in all")
    ap.add_argument("--seconds", type=float, default=10.0)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--out", type=Path, default=RESULT)
    a = ap.parse_args(argv)
    from vs_interfaces.runtime import prepare_environment

    prepare_environment()
    if a.role == "pub":
        publisher(a.topics, a.rate, a.seconds)
        return 0
    if a.role == "sub":
        print(json.dumps(subscriber(a.executor, a.raw, a.topics, a.seconds)), flush=True)
        return 0
    from vs_interfaces.provenance import LoadSampler, write_result

    rows = []
    domain = 150 + os.getpid() % 50
    with LoadSampler() as load:
        for rep in range(a.repeats):
            for raw in (True, False):
                for ex in ("single", "events"):
                    r = pair(ex, raw, a.topics, a.rate, a.seconds, domain)
                    r["repeat"] = rep
                    rows.append(r)
                    print(json.dumps(r), flush=True)
    summary = {}
    for raw in (True, False):
        for ex in ("single", "events"):
            v = sorted(r["cpu_us_per_message"] for r in rows if r["raw"] == raw and r["executor"] == ex)
            summary[f"{ex}_{'raw' if raw else 'deserialized'}"] = {"median_us": v[len(v) // 2], "all_us": v}
    figures = {"topics": a.topics, "rate_per_s": a.rate, "seconds": a.seconds, "runs": rows, "summary": summary}
    write_result(a.out, figures, load=load, command=sys.argv)
    print(json.dumps(summary, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
