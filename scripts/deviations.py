#!/usr/bin/env python3
"""The measured justification of the suite's placement deviations (E1's hand-start shift, E3's robot x), with
Pinocchio on the PA-10 URDF (vs_interfaces/robot/): writes benchmarks/results/deviations.json, from which
docs/DEVIATIONS.md is generated (``--write-docs``; template docs/DEVIATIONS.template.md).

    .venv/bin/python scripts/deviations.py [--write-docs]

E1: for each shift of the start hand pose along x_W (towards the base), the start posture (IK of ʷT_E0 moved by
the shift, the redundancy pulled towards q_E0), the goal camera pose ʷT_Cd = ʷT_M ᶜᵈT_M⁻¹ (the marker where the
start camera sees it at ᶜψ_M(0)), whether the IK reaches it, its posture and the Jacobian's condition number κ
(σ_max / σ_min of the 6x7 ʷJ_C, as vs-servo's singularity guard computes it) at the goal and along the straight
(SE(3)-interpolated) path from start to goal.
E3: the robot's x at which the converged hand pose is exactly ʷT_E0 (ʷT_R = ʷT_E0 ᶜᵈT_M ᴿT_M⁻¹), κ over the turn
(θ = ±8°) for several placements, and the start pose: what the hand at ʷT_E0 sees of the robot at the printed
(sign-corrected) x, the hand placed to see the robot at the reachable x in that same pose.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np
import pinocchio as pin

from vs_interfaces import paper, se3
from vs_interfaces.contract import R_T_M, W_T_E0
from vs_interfaces.kinematics import ArmKinematics

REPO = Path(__file__).resolve().parent.parent
OUT = REPO / "benchmarks" / "results" / "deviations.json"
KV_RESULT = REPO / "benchmarks" / "results" / "paper_kv.json"
KV_STILL_RESULT = REPO / "benchmarks" / "results" / "paper_kv_still.json"
E1_SHIFTS_M = (0.0, 0.05, 0.10, 0.11, 0.12, 0.13, 0.14, 0.15, 0.16, 0.18, 0.20, 0.25, 0.30)
E3_XS_M = (1.938, 1.7, 1.6, 1.55, 1.518, 1.5, 1.45)
PATH_STEPS = 40
#: vs-servo's parameters of the safety layers DEVIATIONS.md lists
SERVO_SAFETY = (
    "max_linear_speed",
    "max_angular_speed",
    "singularity_slowdown",
    "singularity_stop",
    "joint_limit_margin",
    "null_space_gain",
    "on_invalid",
    "fitness_threshold",
    "estimate_timeout",
)
ELBOW = 3  # joint index of the PA-10's elbow (S1 S2 S3 E1 ...): q[3]


def kappa(kin: ArmKinematics, q: np.ndarray) -> float:
    s = np.linalg.svd(kin.w_J_c(q), compute_uv=False)
    return float(s[0] / s[-1])


def _reach(kin: ArmKinematics, target: pin.SE3, q_init: np.ndarray) -> np.ndarray | None:
    try:
        return kin.solve_ik(target, q_init)
    except ValueError:
        return None


def _deg(q: np.ndarray) -> list[float]:
    return [round(math.degrees(float(v)), 1) for v in q]


def e1_row(kin: ArmKinematics, shift: float) -> dict:
    w_T_e0 = pin.SE3(W_T_E0[:3, :3].copy(), W_T_E0[:3, 3].copy())
    start = pin.SE3(w_T_e0.rotation, w_T_e0.translation + np.array([-shift, 0.0, 0.0]))
    q0 = _reach(kin, start, kin.q_e0)
    row: dict = {"shift_m": shift, "start_reached": q0 is not None}
    if q0 is None:
        return row
    w_T_m = kin.w_T_c(q0) * se3.psi_to_se3(paper.E1_START_C_PSI_M)
    w_T_cd = w_T_m * se3.psi_to_se3(paper.E1_GOAL_C_PSI_M).inverse()
    qg = _reach(kin, w_T_cd, q0)
    row |= {
        "q_start_deg": _deg(q0),
        "elbow_start_deg": round(math.degrees(float(q0[ELBOW])), 1),
        "kappa_start": round(kappa(kin, q0), 1),
        "goal_reached": qg is not None,
        # distance of the goal camera from the shoulder (joint 2's axis): the reach argument of the README
        "goal_from_shoulder_m": round(
            float(np.linalg.norm(w_T_cd.translation - kin.w_T_frame(q0, "S2").translation)), 3
        ),
    }
    if qg is None:
        return row
    path_kappa, q = [], q0
    for k in range(1, PATH_STEPS + 1):
        target = pin.SE3.Interpolate(kin.w_T_c(q0), w_T_cd, k / PATH_STEPS)
        q = _reach(kin, target, q)
        if q is None:
            break
        path_kappa.append(kappa(kin, q))
    row |= {
        "q_goal_deg": _deg(qg),
        "elbow_goal_deg": round(math.degrees(float(qg[ELBOW])), 1),
        "kappa_goal": round(kappa(kin, qg), 1),
        "kappa_path_max": round(max(path_kappa), 1) if len(path_kappa) == PATH_STEPS else None,
    }
    return row


def e3_row(kin: ArmKinematics, x: float) -> dict:
    r_T_m = pin.SE3(R_T_M[:3, :3].copy(), R_T_M[:3, 3].copy())
    cd_T_m = se3.psi_to_se3(paper.E1_GOAL_C_PSI_M)
    row: dict = {"initial_x_m": x}
    kappas = []
    for theta_deg in np.linspace(-paper.E3_TURN_AMPLITUDE_DEG, paper.E3_TURN_AMPLITUDE_DEG, 9):
        w_T_r = pin.SE3(pin.utils.rotate("z", math.radians(float(theta_deg))), np.array([x, 0.0, 0.0]))
        q = _reach(kin, w_T_r * r_T_m * cd_T_m.inverse(), kin.q_e0)
        if q is None:
            row |= {"reached": False, "unreached_at_theta_deg": round(float(theta_deg), 1)}
            return row
        kappas.append(kappa(kin, q))
    row |= {"reached": True, "kappa_max_over_turn": round(max(kappas), 1), "kappa_at_rest": round(kappas[4], 1)}
    return row


def e3_exact(kin: ArmKinematics) -> dict:
    """The placement whose converged hand pose is ʷT_E0 itself: ʷT_R = ʷT_E0 ᶜᵈT_M ᴿT_M⁻¹."""
    w_T_e0 = pin.SE3(W_T_E0[:3, :3].copy(), W_T_E0[:3, 3].copy())
    cd_T_m = se3.psi_to_se3(paper.E1_GOAL_C_PSI_M)
    r_T_m = pin.SE3(R_T_M[:3, :3].copy(), R_T_M[:3, 3].copy())
    w_T_r = w_T_e0 * cd_T_m * r_T_m.inverse()
    # the hand starts at ʷT_E0; the marker at the placement of the scenario, seen from there
    w_T_m = pin.SE3(np.eye(3), np.array([paper.E3_INITIAL_X_REACHABLE, 0.0, 0.0])) * r_T_m
    c_psi_m0 = se3.se3_to_psi(w_T_e0.inverse() * w_T_m)
    start_err = np.asarray(c_psi_m0) - np.asarray(paper.E1_GOAL_C_PSI_M)
    return {
        "w_T_r_translation_m": [round(float(v), 6) for v in w_T_r.translation],
        "w_T_r_rotation_is_identity": bool(np.allclose(w_T_r.rotation, np.eye(3), atol=1e-9)),
        "w_T_e0_x_mm": round(1000 * float(W_T_E0[0, 3]), 1),
        "goal_depth_mm": round(1000 * float(paper.E1_GOAL_C_PSI_M[2]), 1),
        "r_T_m_x_mm": round(1000 * float(R_T_M[0, 3]), 1),
        "scenario_initial_x_mm": round(1000 * paper.E3_INITIAL_X_REACHABLE, 1),
        "printed_x_mm": round(1000 * paper.E3_INITIAL_X_PRINTED, 1),
        "start_c_psi_m": [round(float(v), 6) for v in c_psi_m0],
        "start_error_mm": [round(1000 * float(v), 2) for v in start_err[:3]],
        "start_error_norm_mm": round(1000 * float(np.linalg.norm(start_err[:3])), 2),
        "start_error_eps_norm": round(float(np.linalg.norm(start_err[3:])), 6),
    }


def e3_start(kin: ArmKinematics) -> dict:
    """E3's start pose ᶜψ_M(0) from Eq. 15, 20 and 24 (sign corrected) and the hand's start posture that keeps it
    with the robot at the reachable x (``vs_analysis.kinematic_loop.e3_start``): κ at the start, at the goal and
    along the straight path between them."""
    from vs_analysis.kinematic_loop import e3_start as setup

    r_T_m = pin.SE3(R_T_M[:3, :3].copy(), R_T_M[:3, 3].copy())
    cd_T_m = se3.psi_to_se3(paper.E1_GOAL_C_PSI_M)
    w_T_m = pin.SE3(np.eye(3), np.array([paper.E3_INITIAL_X_REACHABLE, 0.0, 0.0])) * r_T_m
    try:
        q0, c_psi_m0 = setup(kin)
    except ValueError:
        return {"start_reached": False}
    w_T_c0 = kin.w_T_c(q0)
    w_T_e0 = kin.w_T_c(kin.q_e0)
    w_T_cd = w_T_m * cd_T_m.inverse()
    qd = _reach(kin, w_T_cd, q0)
    path = []
    q = q0
    for k in range(1, PATH_STEPS + 1):
        q = _reach(kin, pin.SE3.Interpolate(w_T_c0, w_T_cd, k / PATH_STEPS), q)
        if q is None:
            break
        path.append(kappa(kin, q))
    start_err = np.asarray(c_psi_m0[:3]) - np.asarray(paper.E1_GOAL_C_PSI_M[:3])
    return {
        "start_reached": True,
        "start_c_psi_m": [round(float(v), 6) + 0.0 for v in c_psi_m0],  # + 0.0: no "-0.0"
        "start_error_mm": round(1000 * float(np.linalg.norm(start_err)), 1),
        "behind_w_T_e0_mm": [round(1000 * float(v), 1) + 0.0 for v in (w_T_c0.translation - w_T_e0.translation)],
        "q_start": [round(float(v), 6) for v in q0],
        "q_start_deg": _deg(q0),
        "kappa_start": round(kappa(kin, q0), 1),
        # the start posture's nearest joint limit (the elbow folds as the hand draws back towards the shoulder)
        "limit_margin_deg": round(math.degrees(float(np.min(np.minimum(q0 - kin.lower, kin.upper - q0)))), 1),
        "goal_reached": qd is not None,
        "kappa_goal": None if qd is None else round(kappa(kin, qd), 1),
        "kappa_path_max": round(max(path), 1) if len(path) == PATH_STEPS else None,
    }


def measure() -> dict:
    kin = ArmKinematics()
    rows = [e1_row(kin, s) for s in E1_SHIFTS_M]
    reached = [r for r in rows if r.get("goal_reached")]
    from vs_servo.params import SPEC_BY_NAME  # the servo's singularity guard (MoveIt Servo's thresholds)

    slowdown = float(SPEC_BY_NAME["singularity_slowdown"].default)
    stop = float(SPEC_BY_NAME["singularity_stop"].default)
    chosen = next(r for r in rows if r["shift_m"] == round(-paper.E1_HAND_START_SHIFT[0], 6))
    from vs_bringup.presets import PAPER_K_V
    from vs_interfaces.provenance import read_result
    from vs_sim.params import DEFAULT_KI_SCALE, DEFAULT_KP_SCALE

    kv = read_result(KV_RESULT) if KV_RESULT.exists() else None
    kv_still = read_result(KV_STILL_RESULT) if KV_STILL_RESULT.exists() else None
    return {
        # the paper preset's K_V and the E1 sweep it was chosen from (scripts/sweep_result.py of sweeps/paper_kv.yaml)
        "paper_k_v": PAPER_K_V,
        "paper_kv": None if kv is None else kv["figures"] | {"provenance": kv["provenance"]},
        "paper_kv_still": None if kv_still is None else kv_still["figures"] | {"provenance": kv_still["provenance"]},
        # the servo's safety layers (none of them in the paper) and the amplifier's gain scales, as the nodes
        # declare them
        "servo": {n: SPEC_BY_NAME[n].default for n in SERVO_SAFETY},
        "amplifier": {"kp_scale": DEFAULT_KP_SCALE, "ki_scale": DEFAULT_KI_SCALE},
        "e1": {
            "rows": rows,
            "elbow_q_e0_deg": round(math.degrees(float(kin.q_e0[ELBOW])), 1),
            "smallest_reaching_shift_m": min(r["shift_m"] for r in reached) if reached else None,
            "smallest_shift_goal_kappa_below_slowdown_m": min(
                (r["shift_m"] for r in reached if r["kappa_goal"] < slowdown), default=None
            ),
            "smallest_shift_path_kappa_below_slowdown_m": min(
                (r["shift_m"] for r in reached if r.get("kappa_path_max") and r["kappa_path_max"] < slowdown),
                default=None,
            ),
            "singularity_slowdown": slowdown,
            "singularity_stop": stop,
            "chosen_shift_m": chosen["shift_m"],
            "chosen": chosen,
            # the alternatives the text discusses, by name
            "shift_0_15": next(r for r in rows if r["shift_m"] == 0.15),
            "shift_0_20": next(r for r in rows if r["shift_m"] == 0.20),
        },
        "e3": {
            "exact": e3_exact(kin),
            "start": e3_start(kin),
            "turn_amplitude_deg": paper.E3_TURN_AMPLITUDE_DEG,
            "rows": (e3 := [e3_row(kin, x) for x in E3_XS_M]),
            "printed": next(r for r in e3 if r["initial_x_m"] == paper.E3_INITIAL_X),
            "scenario": next(r for r in e3 if r["initial_x_m"] == paper.E3_INITIAL_X_REACHABLE),
            "farther": next(r for r in e3 if r["initial_x_m"] == 1.55),
        },
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--write-docs", action="store_true", help="also regenerate docs/DEVIATIONS.md from the JSON")
    ap.add_argument("--docs-only", action="store_true", help="only regenerate docs/DEVIATIONS.md from the JSON")
    a = ap.parse_args(argv)
    if not a.docs_only:
        from vs_interfaces.provenance import write_result

        figures = measure()
        write_result(OUT, figures, command=["scripts/deviations.py", *(argv or sys.argv[1:])])
        e1 = figures["e1"]
        for r in e1["rows"]:
            print(r)
        print(figures["e3"]["exact"])
        print(figures["e3"]["start"])
        for r in figures["e3"]["rows"]:
            print(r)
        print(f"wrote {OUT}")
    if a.write_docs or a.docs_only:
        from vs_analysis.results_doc import write_deviations

        print(f"wrote {write_deviations()}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
