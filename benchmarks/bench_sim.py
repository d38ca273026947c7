"""vs_sim figures: physics steps per second, render time per stereo pair, and the real-time factor of the
vs-sim node alone in lockstep with an instant responder.

    .venv/bin/python benchmarks/bench_sim.py            # everything (about 40 s on this machine)
    .venv/bin/python benchmarks/bench_sim.py --no-node  # without the ROS node

All figures are wall-clock and depend on the machine's load (2 shared cores): run it on a quiet machine and
read the load average it prints.
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

import numpy as np
import pybullet as p

from vs_interfaces.kinematics import Q_E0
from vs_interfaces.paper import E1_START_C_PSI_M
from vs_sim.core import SimConfig, Simulator, marker_pose_from_start

S = 1_000_000_000


def _pct(xs, q):
    return float(np.percentile(np.asarray(xs), q))


def bench_physics(seconds: float = 5.0) -> None:
    sim = Simulator(SimConfig(clock_mode="lockstep"))
    try:
        rng = np.random.default_rng(0)
        n_frames = int(seconds * 30)
        cmds = rng.uniform(-0.1, 0.1, size=(n_frames, 7))
        t0 = time.perf_counter()
        for k in range(n_frames):
            sim.submit_command(sim.time_ns(), [], cmds[k])
            sim.advance_to_next_frame()
        wall = time.perf_counter() - t0
        steps = sim.step
        # PyBullet's own step alone, same world, for reference
        t1 = time.perf_counter()
        for _ in range(steps):
            p.stepSimulation(physicsClientId=sim.world.client)
        bare = time.perf_counter() - t1
    finally:
        sim.close()
    print(
        f"physics ({sim.rate} Hz step, 7-DoF PA-10, amplifier Eq. 13 + armature motor model + PyBullet), {steps} steps:"
    )
    print(
        f"  Simulator.advance      {steps / wall:8.0f} steps/s  ({wall / steps * 1e6:5.1f} us/step, "
        f"x{steps / sim.rate / wall:.1f} real time without rendering)"
    )
    print(f"  pybullet.stepSimulation {steps / bare:7.0f} steps/s  ({bare / steps * 1e6:5.1f} us/step)")


def bench_render(n: int = 40) -> None:
    print("render (TinyRenderer, E1 start pose, marker + floor + arm in the world), per stereo pair:")
    for w, h in ((320, 240), (640, 480)):
        for room in (False, True):
            sim = Simulator(SimConfig(width=w, height=h, room=room))
            try:
                sim.set_marker_pose(marker_pose_from_start(E1_START_C_PSI_M))
                w_T_c = sim.world.w_T_c()
                sim.stereo.render(sim.world.client, w_T_c)  # warm-up
                ms = []
                for _ in range(n):
                    t0 = time.perf_counter()
                    sim.stereo.render(sim.world.client, w_T_c)
                    ms.append((time.perf_counter() - t0) * 1e3)
            finally:
                sim.close()
            print(
                f"  {w}x{h}{' + room walls' if room else '             '}  median {statistics.median(ms):6.1f} ms"
                f"   p95 {_pct(ms, 95):6.1f} ms   ({n} pairs)"
            )


def bench_node(seconds: float = 10.0, width: int = 320, height: int = 240) -> None:
    from vs_sim.responder import InstantResponder
    from vs_testing import RosGraph

    n_frames = int(seconds * 30)
    with RosGraph() as g:
        r = InstantResponder(g.node, lambda k, t, q: np.zeros(7))
        g.start_node(
            "vs-sim",
            params={"image_width": float(width), "image_height": float(height), "lockstep_timeout": 60.0},
            name="sim",
        )
        g.spin_until(lambda: len(r.frames) >= 1, 120, what="the first frame")
        g.spin_until(lambda: len(r.frames) >= 3, 60, what="frames")  # past the start-up re-publishing
        w0, f0 = time.perf_counter(), len(r.frames)
        g.spin_until(lambda: len(r.frames) >= f0 + n_frames, 600, what=f"{n_frames} frames")
        wall = time.perf_counter() - w0
        t, q, qd = r.trajectory()
        sim_s = (t[f0 + n_frames - 1] - t[f0 - 1]) / S
    print(f"vs-sim node, lockstep, {width}x{height}, instant responder in another process, {n_frames} frames:")
    print(
        f"  real-time factor {sim_s / wall:5.2f}  ({sim_s:.2f} s sim in {wall:.2f} s wall, "
        f"{n_frames / wall:5.1f} frames/s)"
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--no-node", action="store_true", help="skip the ROS node benchmark")
    a = ap.parse_args()
    print(
        f"load average {os.getloadavg()[0]:.2f} {os.getloadavg()[1]:.2f} on {os.cpu_count()} cores; "
        f"q_start = q_e0 = {np.round(Q_E0, 4).tolist()}"
    )
    bench_physics()
    bench_render()
    if not a.no_node:
        bench_node(width=320, height=240)
        bench_node(width=640, height=480, seconds=5.0)


if __name__ == "__main__":
    main()
