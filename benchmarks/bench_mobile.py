"""vs_mobile_target figures: tracking of the profiles (E3's turn, Eq. 21-23; line; circle), odometry against
ground truth, the core's speed, and the node's /clock -> pose round trip over DDS.

    .venv/bin/python benchmarks/bench_mobile.py            # everything (about 1 min on this machine)
    .venv/bin/python benchmarks/bench_mobile.py --no-node  # without the ROS node round trip

Sim-time figures (errors) are deterministic; wall-clock figures depend on the machine's load.
"""

from __future__ import annotations

import argparse
import math
import statistics
import time

import numpy as np
import pinocchio as pin

from vs_interfaces.contract import W_T_E0
from vs_mobile_target.profiles import ProfileSpec, reference
from vs_mobile_target.target import NS_PER_S, MobileTarget, MobileTargetConfig, heading_errors


def frame_ns(k: int) -> int:
    """30 fps frame k, stamped as vs_sim does: round(k·10⁹/30) ns."""
    return (k * NS_PER_S + 15) // 30


def run_profile(spec: ProfileSpec, seconds: float):
    m = MobileTarget(MobileTargetConfig(profile=spec))
    rows = []
    t0 = time.perf_counter()
    for k in range(int(seconds * 30) + 1):
        s = m.advance_to(frame_ns(k))
        rows.append(s)
    wall = time.perf_counter() - t0
    steps = m.config.step_at(rows[-1].world_ns)
    m.close()
    return m.config, rows, wall, steps


def bench_turn():
    spec = ProfileSpec(name="turn", start_delay=5.0)  # a = 8 deg, T = 40 s: the paper's E3
    cfg, rows, wall, steps = run_profile(spec, 5.0 + 80.0)
    moving = [s for s in rows if s.world_ns >= 5 * NS_PER_S]
    theta_d = [reference(spec, s.world_ns / NS_PER_S).theta for s in moving]
    true = [s.true_heading for s in moving]
    odo = [s.odometry.theta for s in moving]
    e_true, e_odo, e_ot = heading_errors(theta_d, true), heading_errors(theta_d, odo), heading_errors(odo, true)
    drift = max(np.linalg.norm(s.w_T_r.translation[:2] - cfg.w_T_r0.translation[:2]) for s in rows)
    e0 = pin.SE3(W_T_E0).inverse()
    e0_p_m = np.array([(e0 * s.w_T_m).translation for s in rows])
    print("E3 turn (a = 8 deg, T = 40 s, start delay 5 s, 80 s = 2 periods, sampled at 30 fps):")
    print(
        f"  heading error theta_d - theta (ground truth): max {e_true['max_deg']:.3f} deg, "
        f"RMS {e_true['rms_deg']:.3f} deg"
    )
    print(
        f"  heading error theta_d - theta (odometry):     max {e_odo['max_deg']:.3f} deg, "
        f"RMS {e_odo['rms_deg']:.3f} deg"
    )
    peak_rate = spec.turn_amplitude * 2 * math.pi / spec.turn_period
    print(
        f"  predicted lag at the peak rate {math.degrees(peak_rate):.2f} deg/s: "
        f"{math.degrees(peak_rate * 0.34 / (2 * cfg.turn_gains.kp)):.3f} deg (kp = {cfg.turn_gains.kp}, b = 0.34 m)"
    )
    print(
        f"  odometry vs ground-truth heading: max {e_ot['max_deg']:.4f} deg; "
        f"base drift on the spot: max {drift * 1e3:.2f} mm"
    )
    print(
        f"  marker in E0 at t = 0: {np.round(e0_p_m[0], 4).tolist()} m; lateral swing (x_E0) over the run: "
        f"{(e0_p_m[:, 0].min()) * 1e3:.1f} .. {(e0_p_m[:, 0].max()) * 1e3:.1f} mm "
        f"(300 mm arm * sin 8 deg = {300 * math.sin(math.radians(8)):.1f} mm)"
    )
    print(
        f"  core speed: {steps} physics steps in {wall:.2f} s wall = {wall / steps * 1e6:.1f} us/step, "
        f"{wall / len(rows) * 1e3:.2f} ms per 30 fps frame, {rows[-1].world_ns / NS_PER_S / wall:.1f}x real time"
    )


def bench_track(spec: ProfileSpec, seconds: float, label: str):
    cfg, rows, wall, steps = run_profile(spec, seconds)
    errs, odo = [], []
    for s in rows:
        ref = reference(spec, s.world_ns / NS_PER_S)
        r0_T_r = cfg.w_T_r0.inverse() * s.w_T_r
        errs.append(math.hypot(ref.x - r0_T_r.translation[0], ref.y - r0_T_r.translation[1]))
        odo.append(math.hypot(s.odometry.x - r0_T_r.translation[0], s.odometry.y - r0_T_r.translation[1]))
    e = np.array(errs) * 1e3
    print(
        f"{label}: position error vs reference max {e.max():.2f} mm, RMS {np.sqrt(np.mean(e**2)):.2f} mm; "
        f"odometry vs ground truth at the end {odo[-1] * 1e3:.2f} mm (max {max(odo) * 1e3:.2f} mm); "
        f"{wall / steps * 1e6:.1f} us/step"
    )


def bench_node(n: int = 600):
    import sys
    from pathlib import Path

    import psutil

    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "graph"))
    from test_mobile_node import ClockDriver  # the test's lockstep driver

    from vs_testing import RosGraph

    with RosGraph() as g:
        node = g.start_node("vs-mobile-target", name="mobile", params={"profile": "turn", "start_delay": 0.0})
        clock = ClockDriver(g)
        proc = psutil.Process(node.proc.pid)
        lat = []
        for k in range(n):  # vs_sim's /clock: every 120 Hz joint-state sample, round(k·10⁹/120) ns
            if k == 20:
                cpu0 = sum(proc.cpu_times()[:2])
            t0 = time.perf_counter()
            clock.tick((k * NS_PER_S + 60) // 120)
            lat.append(time.perf_counter() - t0)
        cpu = sum(proc.cpu_times()[:2]) - cpu0
        lat_ms = sorted(x * 1e3 for x in lat[20:])
        print(
            f"node round trip (/clock published -> all 4 outputs received, 120 Hz stamps as vs_sim's, {n} clocks): "
            f"median {statistics.median(lat_ms):.2f} ms, p95 {lat_ms[int(0.95 * len(lat_ms))]:.2f} ms, "
            f"max {lat_ms[-1]:.2f} ms; node CPU {cpu / (n - 20) * 1e3:.2f} ms per /clock "
            f"(= {cpu / (n - 20) * 120 * 100:.0f} % of a core at vs_sim's 120 Hz clock)"
        )


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--no-node", action="store_true", help="skip the ROS node round trip")
    a = ap.parse_args()
    bench_turn()
    bench_track(
        ProfileSpec(name="line", line_distance=0.3, line_speed=0.05, start_delay=1.0),
        31.0,
        "line 0.3 m at 0.05 m/s (30 s)",
    )
    bench_track(
        ProfileSpec(name="line", line_distance=0.3, line_speed=0.2, start_delay=1.0),
        31.0,
        "line 0.3 m at 0.2 m/s (30 s)",
    )
    bench_track(
        ProfileSpec(name="circle", circle_radius=0.5, circle_speed=0.05, start_delay=1.0),
        64.0,
        "circle r = 0.5 m at 0.05 m/s (one lap, 63 s)",
    )
    if not a.no_node:
        bench_node()


if __name__ == "__main__":
    main()
