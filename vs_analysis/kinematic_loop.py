"""A pure-kinematic closed loop of the servo controller and the PA-10 (no ROS, no GA, no dynamics).

Corke-style experiment object: ``KinematicLoop(...).run(duration)`` returns a ``History`` (time × signals) of
every frame: ``q``, ``q_dot_d``, ``status``, ``velocity_scale``, ``condition_number``, ``c_psi_err`` (the true
pose error ᶜT_{C,Cd} as ψ) and ``e0_dpsi`` (Eq. 16, what the recorded runs' analysis computes), for
``vs_analysis.metrics``. The E1 poses are the paper's (``vs_interfaces.paper``).
Used by the unit tests (convergence from the E1 start), by the gain tuning (``python -m vs_analysis.tuning``)
and by the benchmark.

The model of one frame k (period ``frame_dt``, sim time t_k = k·frame_dt), as in the suite's lockstep:
the "recogniser" sees the true ᶜT_M(t_k) = ʷT_C(q(t_k))⁻¹ ʷT_M(t_k) (``w_T_m``: a pose, or a function of t
for a moving target), optionally with Gaussian noise
(``noise_position`` [m] per axis, ``noise_eps`` per quaternion-vector component) and ``estimate_delay``
whole frames late; the controller answers with q̇_d, which takes effect ``latency`` seconds later and is
held until the next command takes effect. The joints follow q̇_d through a first-order lag
``joint_tau`` (0 = exactly), integrated with ``substep``. Everything is seeded: runs are deterministic.
"""

from __future__ import annotations

from collections import deque

import numpy as np
import pinocchio as pin

from vs_interfaces import se3
from vs_interfaces.contract import R_T_M
from vs_interfaces.kinematics import ArmKinematics
from vs_interfaces.paper import (
    E1_GOAL_C_PSI_M,
    E1_HAND_START_SHIFT,
    E1_START_C_PSI_M,
    E3_INITIAL_X,
    E3_INITIAL_X_REACHABLE,
)
from vs_servo.control import ServoController
from vs_servo.goals import ConstantGoal

from .history import History


def world_marker_for(kin: ArmKinematics, q: np.ndarray, c_psi_m) -> pin.SE3:
    """ʷT_M such that the camera at joint angles q sees the marker at ᶜψ_M."""
    return kin.w_T_c(q) * se3.psi_to_se3(c_psi_m)


def e1_setup(kin: ArmKinematics, shift=E1_HAND_START_SHIFT) -> tuple[np.ndarray, pin.SE3]:
    """(q0, ʷT_M) for E1: the hand at ʷT_E0 moved by ``shift`` (Σ_W) [m], the marker where that camera sees
    it at ᶜψ_M(0) = E1_START_C_PSI_M (vs_interfaces.paper; the shift is the suite's documented deviation)."""
    w_T_e0 = kin.w_T_c(kin.q_e0)
    q0 = kin.solve_ik(pin.SE3(w_T_e0.rotation, w_T_e0.translation + np.asarray(shift, float)), kin.q_e0)
    return q0, world_marker_for(kin, q0, E1_START_C_PSI_M)


def e3_start(kin: ArmKinematics) -> tuple[np.ndarray, np.ndarray]:
    """(q0, ᶜψ_M(0)) for E3: ᶜψ_M(0) is what the hand at ʷT_E0 (Eq. 15) sees of the marker on the robot at the
    paper's (sign-corrected) ʷT_R(0) (Eq. 20, 24-25); q0 places the hand where it sees the robot at the suite's
    reachable x in that same relative pose, ʷT_C(0) = ʷT_M ᶜT_M(0)⁻¹ (docs/DEVIATIONS.md)."""
    r_T_m = pin.SE3(R_T_M[:3, :3].copy(), R_T_M[:3, 3].copy())
    c_T_m0 = kin.w_T_c(kin.q_e0).inverse() * pin.SE3(np.eye(3), np.array([E3_INITIAL_X, 0.0, 0.0])) * r_T_m
    w_T_m = pin.SE3(np.eye(3), np.array([E3_INITIAL_X_REACHABLE, 0.0, 0.0])) * r_T_m
    return kin.solve_ik(w_T_m * c_T_m0.inverse(), kin.q_e0), se3.se3_to_psi(c_T_m0)


class KinematicLoop:
    def __init__(
        self,
        controller: ServoController,
        kin: ArmKinematics | None = None,
        *,
        q0=None,
        w_T_m=None,
        goal=None,
        frame_dt: float = 1.0 / 30.0,
        latency: float = 0.030,
        estimate_delay: int = 0,
        joint_tau: float = 0.0,
        substep: float = 1.0 / 600.0,
        noise_position: float = 0.0,
        noise_eps: float = 0.0,
        seed: int = 0,
        target_twist=None,
    ):
        self.ctrl = controller
        self.kin = kin or ArmKinematics()
        self.q = np.array(self.kin.q_e0 if q0 is None else q0, dtype=float)
        self.w_T_m = w_T_m if w_T_m is not None else world_marker_for(self.kin, self.q, E1_START_C_PSI_M)
        self.goal = goal or ConstantGoal(E1_GOAL_C_PSI_M)
        self.frame_dt, self.latency, self.delay = float(frame_dt), float(latency), int(estimate_delay)
        self.joint_tau, self.substep = float(joint_tau), float(substep)
        self.noise_position, self.noise_eps = float(noise_position), float(noise_eps)
        self.rng = np.random.default_rng(seed)
        self.w_T_e0 = self.kin.w_T_c(self.kin.q_e0)
        #: optional (stamp [s]) -> [ʷṙ_M; ʷω_M] or None: the target twist handed to the controller
        #: (``feedforward: goal_target``), e.g. a filter's estimate or, in a test, the true twist
        self.target_twist = target_twist

    def marker_at(self, t: float) -> pin.SE3:
        return self.w_T_m(t) if callable(self.w_T_m) else self.w_T_m

    def _measure(self, q: np.ndarray, t: float) -> pin.SE3:
        c_T_m = self.kin.w_T_c(q).inverse() * self.marker_at(t)
        if self.noise_position > 0.0 or self.noise_eps > 0.0:
            dp = self.rng.normal(scale=self.noise_position, size=3)
            deps = self.rng.normal(scale=self.noise_eps, size=3)
            d_R = pin.Quaternion(np.concatenate([deps, [np.sqrt(max(0.0, 1.0 - deps @ deps))]])).matrix()
            c_T_m = pin.SE3(d_R @ c_T_m.rotation, c_T_m.translation + dp)
        return c_T_m

    def run(self, duration: float) -> History:
        kin, n = self.kin, int(round(duration / self.frame_dt)) + 1
        rec: dict[str, list] = {
            k: [] for k in ("t", "q", "q_dot_d", "status", "velocity_scale", "condition_number", "c_psi_err", "e0_dpsi")
        }
        q, q_dot = self.q.copy(), np.zeros(7)
        pending: deque[tuple[float, np.ndarray]] = deque()  # (time it takes effect, q̇_d)
        seen: deque[tuple[float, pin.SE3]] = deque()  # estimates waiting for their delay
        cmd = np.zeros(7)
        for k in range(n):
            t = k * self.frame_dt
            seen.append((t, self._measure(q, t)))
            if len(seen) > self.delay:
                stamp, c_T_m = seen.popleft()
                g = self.goal.sample(stamp)
                w_T_c = kin.w_T_c(q)
                tw = None if self.target_twist is None else self.target_twist(stamp)
                r = self.ctrl.step(
                    c_T_m, stamp, g, q, w_T_c.rotation, kin.w_J_c(q), valid=True, fitness=0.9, target_twist=tw
                )
                q_dot_d, status, scale, kappa = r.q_dot_d, int(r.status), r.velocity_scale, r.condition_number
            else:
                q_dot_d, status, scale, kappa = np.zeros(7), 4, 1.0, float("nan")
            pending.append((t + self.latency, q_dot_d))
            # the true error at t (what the evaluation sees)
            g = self.goal.sample(t)
            w_T_m = self.marker_at(t)
            c_T_cd = (kin.w_T_c(q).inverse() * w_T_m) * g.cd_T_m.inverse()
            w_T_cd = w_T_m * g.cd_T_m.inverse()
            e0 = se3.se3_to_psi(self.w_T_e0.inverse() * w_T_cd) - se3.se3_to_psi(self.w_T_e0.inverse() * kin.w_T_c(q))
            for key, v in (
                ("t", t),
                ("q", q.copy()),
                ("q_dot_d", q_dot_d),
                ("status", status),
                ("velocity_scale", scale),
                ("condition_number", kappa),
                ("c_psi_err", se3.se3_to_psi(c_T_cd)),
                ("e0_dpsi", e0),
            ):
                rec[key].append(v)
            # integrate the joints to the next frame
            t_next = t + self.frame_dt
            tt = t
            while tt < t_next - 1e-12:
                while pending and pending[0][0] <= tt + 1e-12:
                    cmd = pending.popleft()[1]
                h = min(self.substep, t_next - tt)
                if pending and pending[0][0] < tt + h:
                    h = max(pending[0][0] - tt, 1e-9)
                if self.joint_tau > 0.0:
                    a = 1.0 - np.exp(-h / self.joint_tau)
                    q_dot_new = q_dot + a * (cmd - q_dot)
                    q = q + 0.5 * (q_dot + q_dot_new) * h
                    q_dot = q_dot_new
                else:
                    q_dot = cmd
                    q = q + cmd * h
                tt += h
        self.q = q
        return History.from_rows(rec.pop("t"), rec)
