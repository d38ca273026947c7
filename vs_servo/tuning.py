"""Gain tuning on the pure-kinematic closed loop (the paper gives no K_Pp, K_Vp, K_Po, K_Vo).

    python -m vs_servo.tuning            # the grid, E1 from the suite's start, printed as a table

Each candidate runs E1 (``kinematic_loop.e1_setup``) for 12 s in two conditions:

* ``ideal``  — perfect pose, 30 ms command latency (the lockstep default);
* ``real``   — recognition noise (3 mm per axis, 0.005 per ε component, Gaussian, seeded), 30 ms latency
  plus one whole frame of estimate delay, and joints that follow q̇_d with a 50 ms first-order lag.

and reports the settling time (|Δr| ≤ 5 mm and |Δε| ≤ 0.005 for good), the overshoot of the hand pose in
Σ_E0 (Eq. 16; largest component, mm and ε), the hand jitter after settling (RMS of |Δr| over the last 4 s)
and, in the ideal condition, the number of sign reversals of q̇_d after 6 s (oscillation; under noise
every command reverses, so it is not counted there). K_Po = 2 K_Pp throughout: with ᶜΔε =
sin(θ/2)·axis, it makes the angle converge at the position's rate, so the hand moves on a near-straight
path and the marker stays near the image centre.
"""
from __future__ import annotations

import argparse
import itertools

import numpy as np

from vs_interfaces.kinematics import ArmKinematics

from . import params as P
from .control import ServoController, ServoParams
from .kinematic_loop import KinematicLoop, e1_setup

CONDITIONS = {
    "ideal": dict(latency=0.030),
    "real": dict(latency=0.030, estimate_delay=1, joint_tau=0.05, noise_position=0.003, noise_eps=0.005),
}


def evaluate(values: dict, kin: ArmKinematics, condition: str, duration: float = 12.0, seed: int = 1) -> dict:
    q0, w_T_m = e1_setup(kin)
    sp = ServoParams.from_values(values, kin.lower, kin.upper, kin.velocity_limits)
    loop = KinematicLoop(ServoController(sp, jacobian_fn=kin.w_J_c), kin, q0=q0, w_T_m=w_T_m, seed=seed,
                         **CONDITIONS[condition])
    h = loop.run(duration)
    over = h.overshoot()
    tail = h.t >= duration - 4.0
    return dict(settle=h.settling_time(), over_mm=1e3 * over[:3].max(), over_eps=over[3:].max(),
                jitter_mm=1e3 * float(np.sqrt(np.mean(h.position_error[tail] ** 2))),
                reversals=h.reversals(6.0) if condition == "ideal" else -1, min_scale=float(h.velocity_scale.min()),
                kappa_max=float(np.nanmax(h.condition_number)))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--k-pp", type=float, nargs="+", default=[0.6, 0.9, 1.2, 1.5, 2.0, 3.0])
    ap.add_argument("--k-v", type=float, nargs="+", default=[0.0, 0.1, 0.3],
                    help="K_Vp = K_Vo values to try")
    ap.add_argument("--tau", type=float, nargs="+", default=[0.1], help="rate_filter_tau values")
    args = ap.parse_args(argv)
    kin = ArmKinematics()
    base = P.validate(P.DEFAULTS)
    print(f"{'K_Pp':>5} {'K_Po':>5} {'K_V':>4} {'tau':>4} | {'cond':>5} {'settle s':>8} {'over mm':>7} "
          f"{'over eps':>8} {'jitter mm':>9} {'revs':>5} {'min scale':>9}")
    for k_pp, k_v, tau in itertools.product(args.k_pp, args.k_v, args.tau):
        values = dict(base, k_pp=k_pp, k_po=2.0 * k_pp, k_vp=k_v, k_vo=k_v, rate_filter_tau=tau)
        for cond in CONDITIONS:
            r = evaluate(values, kin, cond)
            print(f"{k_pp:5.2f} {2 * k_pp:5.2f} {k_v:4.2f} {tau:4.2f} | {cond:>5} {r['settle']:8.2f} "
                  f"{r['over_mm']:7.2f} {r['over_eps']:8.4f} {r['jitter_mm']:9.2f} {r['reversals'] if r['reversals'] >= 0 else '-':>5} "
                  f"{r['min_scale']:9.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
