"""vs_servo figures: the core's time per control step, the pure-kinematic E1 step response with the
default gains, and the node's input-to-command latency over DDS.

    .venv/bin/python benchmarks/bench_servo.py            # everything (about 30 s on this machine)
    .venv/bin/python benchmarks/bench_servo.py --no-node  # without the ROS node

Sim-time figures (settling, overshoot) are deterministic; wall-clock figures depend on the machine's load.
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from vs_analysis.kinematic_loop import KinematicLoop, e1_setup
from vs_analysis.metrics import overshoot, position_norm, settling
from vs_analysis.tuning import CONDITIONS
from vs_interfaces import se3
from vs_interfaces.kinematics import ArmKinematics
from vs_interfaces.paper import E1_START_C_PSI_M
from vs_interfaces.params import resolve
from vs_servo import params as P
from vs_servo.control import ServoController, ServoParams
from vs_servo.goals import ConstantGoal

S = 1_000_000_000


def _controller(kin, **kw):
    values = resolve(P.SPECS, kw)
    return ServoController(ServoParams.from_values(values, kin.lower, kin.upper, kin.velocity_limits), kin.w_J_c)


def _pct(xs, p):
    return float(np.percentile(np.asarray(xs), p))


def bench_core(n: int = 3000) -> None:
    kin = ArmKinematics()
    q = kin.q_e0.copy()
    goal = ConstantGoal(P.E1_GOAL_C_PSI_M).sample(0.0)
    rng = np.random.default_rng(0)
    poses = [
        se3.psi_to_se3(np.array(E1_START_C_PSI_M) + np.r_[rng.normal(0, 0.003, 3), rng.normal(0, 0.003, 3)])
        for _ in range(n)
    ]
    ctrl = _controller(kin)
    step_us, full_us = [], []
    for k, c_T_m in enumerate(poses):
        t0 = time.perf_counter()
        w_T_c = kin.w_T_c(q)
        J = kin.w_J_c(q)
        t1 = time.perf_counter()
        ctrl.step(c_T_m, k / 30, goal, q, w_T_c.rotation, J)
        t2 = time.perf_counter()
        step_us.append((t2 - t1) * 1e6)
        full_us.append((t2 - t0) * 1e6)
    print(
        f"core: ServoController.step (Eq. 6-12 + safety, incl. the look-ahead Jacobian only near singularities), "
        f"{n} steps:"
    )
    print(f"  step              median {statistics.median(step_us):7.1f} us   p95 {_pct(step_us, 95):7.1f} us")
    print(f"  FK + Jacobian + step median {statistics.median(full_us):4.1f} us   p95 {_pct(full_us, 95):7.1f} us")


def bench_loop() -> None:
    kin = ArmKinematics()
    q0, w_T_m = e1_setup(kin)
    print("pure-kinematic E1 (start: hand at w_T_E0 moved 0.25 m towards the base; default gains):")
    for cond, kw in CONDITIONS.items():
        loop = KinematicLoop(_controller(kin), kin, q0=q0, w_T_m=w_T_m, seed=1, **kw)
        t0 = time.perf_counter()
        h = loop.run(12.0)
        wall = time.perf_counter() - t0
        over = overshoot(h.e0_dpsi)
        print(
            f"  {cond:5s} settling (E0 dpsi, each within 5 mm / 0.005) {settling(h)['all_s']} s, overshoot "
            f"{1e3 * over[:3].max():.2f} mm / {over[3:].max():.4f}, "
            f"final |dr| {1e3 * position_norm(h.c_psi_err)[-1]:.2f} mm,"
            f" min velocity scale {h.velocity_scale.min():.2f}  ({len(h.t)} frames in {wall:.2f} s wall)"
        )


def bench_node(n: int = 300, rate: float = 30.0) -> None:
    """Latency from publishing a PoseEstimate (its frame joint state already there) to receiving the
    command, through a real vs-servo process; estimates at ``rate`` Hz (wall)."""
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import JointState

    from vs_interfaces.contract import FRAME_CAMERA, TOPICS, qos
    from vs_interfaces.conversions import arrays_to_joint_state, ns_to_stamp, se3_to_pose, stamp_to_ns
    from vs_interfaces.msg import PoseEstimate
    from vs_testing import RosGraph

    kin = ArmKinematics()
    with RosGraph() as g:
        g.start_node("vs-servo", name="servo")
        got: dict[int, float] = {}
        g.node.create_subscription(
            JointState,
            TOPICS.joint_command,
            lambda m: got.setdefault(stamp_to_ns(m.header.stamp), time.perf_counter()),
            qos("command"),
        )
        pub_clock = g.publisher(TOPICS.clock, Clock, "clock")
        pub_js = g.publisher(TOPICS.frame_joint_states, JointState, "sensor")
        pub_est = g.publisher(TOPICS.pose_estimate, PoseEstimate, "state")
        g.spin_until(
            lambda: pub_est.get_subscription_count() > 0 and g.node.count_publishers(TOPICS.joint_command) > 0,
            60,
            what="vs-servo up",
        )
        g.spin_for(1.0)
        sent: dict[int, float] = {}
        est = PoseEstimate()
        est.header.frame_id = FRAME_CAMERA
        est.fitness, est.valid, est.estimator = 0.9, True, "ga"
        pose = se3_to_pose(se3.psi_to_se3(E1_START_C_PSI_M))
        for k in range(1, n + 1):
            ns = k * S // 30
            stamp = ns_to_stamp(ns)
            pub_clock.publish(Clock(clock=stamp))
            pub_js.publish(arrays_to_joint_state(stamp, position=kin.q_e0, velocity=np.zeros(7), effort=np.zeros(7)))
            g.spin_for(0.002)  # the joint state first, as vs_sim does
            est.header.stamp = stamp
            est.pose = pose
            sent[ns] = time.perf_counter()
            pub_est.publish(est)
            g.spin_for(1.0 / rate)
        g.spin_until(lambda: len(got) >= n, 30, what=f"{n} commands")
        lat = [(got[ns] - sent[ns]) * 1e3 for ns in sent if ns in got]
    print(f"node: PoseEstimate -> command latency over DDS (vs-servo process, {len(lat)} estimates at {rate:g} Hz):")
    print(f"  median {statistics.median(lat):.2f} ms   p95 {_pct(lat, 95):.2f} ms   max {max(lat):.2f} ms")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--no-node", action="store_true", help="skip the ROS node latency")
    args = ap.parse_args()
    bench_core()
    bench_loop()
    if not args.no_node:
        bench_node()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
