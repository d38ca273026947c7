"""Gain tuning on the pure-kinematic closed loop (the paper gives no K_Pp, K_Vp, K_Po, K_Vo).

    python -m vs_analysis.tuning            # the grid, E1 from the suite's start, printed as a table

Each candidate runs E1 (``kinematic_loop.e1_setup``) for 12 s in two conditions:

* ``ideal``  — perfect pose, 30 ms command latency (the lockstep default);
* ``real``   — recognition noise (3 mm per axis, 0.005 per ε component, Gaussian, seeded), 30 ms latency
  plus one whole frame of estimate delay, and joints that follow q̇_d with a 50 ms first-order lag.

and reports the settling time (``vs_analysis.metrics.settling`` on ᴱ⁰Δψ, Eq. 16: every position component
within ±5 mm and every ε component within ±0.005 for good, the definition the recorded runs' analysis uses),
the overshoot of the hand pose in Σ_E0 (Eq. 16; largest component, mm and ε), the hand jitter after settling
(RMS of |Δr| over the last 4 s) and, in the ideal condition, the number of sign reversals of q̇_d after 6 s
(oscillation; under noise every command reverses, so it is not counted there). With ``--sim`` a third
condition, ``sim``, closes the loop through vs_sim's pure core instead (PyBullet dynamics, the servo
amplifier of Eq. 13, the 30 ms command latency; ground-truth poses with the ``real`` noise and one frame
of delay; no ROS, no rendering). K_Po = 2 K_Pp throughout: with ᶜΔε = sin(θ/2)·axis, it makes the angle
converge at the position's rate, so the hand moves on a near-straight
path and the marker stays near the image centre.
"""

from __future__ import annotations

import argparse
import itertools

import numpy as np

from vs_interfaces.kinematics import ArmKinematics
from vs_interfaces.params import resolve
from vs_servo import params as P
from vs_servo.control import ServoController, ServoParams

from .history import History
from .kinematic_loop import KinematicLoop, e1_setup
from .metrics import overshoot, position_norm, reversals, settling

CONDITIONS = {
    "ideal": dict(latency=0.030),
    "real": dict(latency=0.030, estimate_delay=1, joint_tau=0.05, noise_position=0.003, noise_eps=0.005),
}


def evaluate(values: dict, kin: ArmKinematics, condition: str, duration: float = 12.0, seed: int = 1) -> dict:
    q0, w_T_m = e1_setup(kin)
    sp = ServoParams.from_values(values, kin.lower, kin.upper, kin.velocity_limits)
    loop = KinematicLoop(
        ServoController(sp, jacobian_fn=kin.w_J_c), kin, q0=q0, w_T_m=w_T_m, seed=seed, **CONDITIONS[condition]
    )
    h = loop.run(duration)
    over = overshoot(h.e0_dpsi)
    tail = h.t >= duration - 4.0
    return dict(
        settle=_settle(h),
        over_mm=1e3 * over[:3].max(),
        over_eps=over[3:].max(),
        jitter_mm=1e3 * float(np.sqrt(np.mean(position_norm(h.c_psi_err)[tail] ** 2))),
        reversals=reversals(h.t, h.q_dot_d, 6.0) if condition == "ideal" else -1,
        min_scale=float(h.velocity_scale.min()),
        kappa_max=float(np.nanmax(h.condition_number)),
    )


def _settle(h: History) -> float:
    t = settling(h)["all_s"]
    return float("inf") if t is None else t


def evaluate_sim(values: dict, kin: ArmKinematics, duration: float = 12.0, seed: int = 1) -> dict:
    """E1 through vs_sim's core (PyBullet + amplifier), poses from ground truth with noise and delay."""
    from collections import deque

    import pinocchio as pin

    from vs_interfaces import se3
    from vs_interfaces.contract import JOINT_NAMES
    from vs_servo.goals import ConstantGoal
    from vs_sim.core import SimConfig, Simulator

    q0, w_T_m = e1_setup(kin)
    sp = ServoParams.from_values(values, kin.lower, kin.upper, kin.velocity_limits)
    ctrl = ServoController(sp, jacobian_fn=kin.w_J_c)
    goal = ConstantGoal(values["goal_c_psi_m"])
    w_T_cd = w_T_m * goal.cd_T_m.inverse()
    sim = Simulator(SimConfig(q_start=tuple(q0)))
    rng = np.random.default_rng(seed)
    cond = CONDITIONS["real"]
    seen: deque = deque()
    e0_T_w = kin.w_T_c(kin.q_e0).inverse()
    e0_psi_d = se3.se3_to_psi(e0_T_w * w_T_cd)
    t_l, err, e0_dpsi, scale = [], [], [], []
    try:
        for _ in range(int(round(duration * 30)) + 1):
            s = sim.joint_sample()
            w_T_c = kin.w_T_c(s.q)
            c_T_m = w_T_c.inverse() * w_T_m
            d_eps = rng.normal(scale=cond["noise_eps"], size=3)
            d_R = pin.Quaternion(np.r_[d_eps, np.sqrt(1 - d_eps @ d_eps)]).matrix()
            seen.append(
                (
                    s.stamp_ns,
                    pin.SE3(d_R @ c_T_m.rotation, c_T_m.translation + rng.normal(scale=cond["noise_position"], size=3)),
                )
            )
            if len(seen) > cond["estimate_delay"]:
                stamp_ns, est = seen.popleft()
                r = ctrl.step(est, stamp_ns * 1e-9, goal.sample(0.0), s.q, w_T_c.rotation, kin.w_J_c(s.q))
                sim.submit_command(s.stamp_ns, JOINT_NAMES, r.q_dot_d)  # answers the current frame
                scale.append(r.velocity_scale)
            t_l.append(s.stamp_ns * 1e-9)
            err.append(se3.se3_to_psi(w_T_c.inverse() * w_T_cd))
            e0_dpsi.append(e0_psi_d - se3.se3_to_psi(e0_T_w * w_T_c))  # Eq. (16)
            sim.advance_to_next_frame()
    finally:
        sim.close()
    h = History.from_rows(t_l, {"c_psi_err": err, "e0_dpsi": e0_dpsi})
    tail = h.t >= duration - 4.0
    return dict(
        settle=_settle(h),
        over_mm=float("nan"),
        over_eps=float("nan"),
        jitter_mm=1e3 * float(np.sqrt(np.mean(position_norm(h.c_psi_err)[tail] ** 2))),
        reversals=-1,
        min_scale=float(min(scale)),
        kappa_max=float("nan"),
    )


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--k-pp", type=float, nargs="+", default=[0.6, 0.9, 1.2, 1.5, 2.0, 3.0])
    ap.add_argument("--k-v", type=float, nargs="+", default=[0.0, 0.1, 0.3], help="K_Vp = K_Vo values to try")
    ap.add_argument("--tau", type=float, nargs="+", default=[0.1], help="rate_filter_tau values")
    ap.add_argument("--sim", action="store_true", help="also close the loop through vs_sim's core (PyBullet)")
    args = ap.parse_args(argv)
    kin = ArmKinematics()
    base = resolve(P.SPECS, {})
    print(
        f"{'K_Pp':>5} {'K_Po':>5} {'K_V':>4} {'tau':>4} | {'cond':>5} {'settle s':>8} {'over mm':>7} "
        f"{'over eps':>8} {'jitter mm':>9} {'revs':>5} {'min scale':>9}"
    )
    for k_pp, k_v, tau in itertools.product(args.k_pp, args.k_v, args.tau):
        values = dict(base, k_pp=k_pp, k_po=2.0 * k_pp, k_vp=k_v, k_vo=k_v, rate_filter_tau=tau)
        for cond in list(CONDITIONS) + (["sim"] if args.sim else []):
            r = evaluate_sim(values, kin) if cond == "sim" else evaluate(values, kin, cond)
            revs = r["reversals"] if r["reversals"] >= 0 else "-"
            print(
                f"{k_pp:5.2f} {2 * k_pp:5.2f} {k_v:4.2f} {tau:4.2f} | {cond:>5} {r['settle']:8.2f} "
                f"{r['over_mm']:7.2f} {r['over_eps']:8.4f} {r['jitter_mm']:9.2f} {revs:>5} {r['min_scale']:9.2f}"
            )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
