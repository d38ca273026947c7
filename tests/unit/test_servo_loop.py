"""vs_servo on the PA-10 (Pinocchio on the suite's URDF) in a pure-kinematic closed loop: no ROS, no GA.

E1: from ᶜψ_M(0) = [−70, 70, 1000 mm, 0.1, −0.2, 0.12] to ᶜᵈψ_M = [0, 10, 900 mm, 0, 0, 0] with perfect
poses (and once with recognition noise and delay); the arm stays within its limits when the goal is out of
reach; a lost target holds the arm; E2's sinusoid is tracked.
"""

from __future__ import annotations

import numpy as np
from servo_setup import controller

from vs_analysis.kinematic_loop import KinematicLoop, e1_setup, world_marker_for
from vs_analysis.metrics import orientation_norm, overshoot, position_norm, reversals, settling
from vs_interfaces.paper import E1_START_C_PSI_M
from vs_servo import params as P
from vs_servo.control import StatusCode
from vs_servo.goals import SinusoidGoal


def test_e1_converges_with_perfect_poses(kin):
    q0, w_T_m = e1_setup(kin)
    loop = KinematicLoop(controller(kin), kin, q0=q0, w_T_m=w_T_m)
    h = loop.run(10.0)
    assert np.allclose(h.c_psi_err[0], [0.259, 0.278, 0.189, 0.1, -0.2, 0.12], atol=2e-3)  # the E1 start
    assert position_norm(h.c_psi_err)[-1] < 1e-4 and orientation_norm(h.c_psi_err)[-1] < 1e-4
    assert settling(h)["all_s"] <= 5.0
    assert np.all(overshoot(h.e0_dpsi)[:3] < 1e-3) and np.all(overshoot(h.e0_dpsi)[3:] < 1e-3)  # no overshoot
    assert reversals(h.t, h.q_dot_d, 2.0) == 0  # no oscillation of the command
    # the error never grows (a monotone step response), limits respected
    assert np.all(np.diff(position_norm(h.c_psi_err)) <= 1e-9)
    assert np.all(h.q >= kin.lower) and np.all(h.q <= kin.upper)
    assert np.all(np.abs(h.q_dot_d) <= kin.velocity_limits + 1e-12)
    assert set(np.unique(h.status)) <= {StatusCode.TRACKING, StatusCode.LIMIT}
    assert h.status[-1] == StatusCode.TRACKING


def test_e1_converges_with_noise_delay_and_joint_lag(kin):
    q0, w_T_m = e1_setup(kin)
    loop = KinematicLoop(
        controller(kin),
        kin,
        q0=q0,
        w_T_m=w_T_m,
        latency=0.030,
        estimate_delay=1,
        joint_tau=0.05,
        noise_position=0.003,
        noise_eps=0.005,
        seed=4,
    )
    h = loop.run(12.0)
    assert settling(h, position_band=0.008, orientation_band=0.006)["all_s"] <= 6.0
    tail = h.t >= 8.0
    assert np.sqrt(np.mean(position_norm(h.c_psi_err)[tail] ** 2)) < 0.005


def test_unreachable_goal_from_w_T_e0_stops_safely_at_a_limit(kin):
    # From ʷT_E0 itself the E1 goal is out of the arm's reach: the controller must not blow up.
    loop = KinematicLoop(controller(kin), kin, q0=kin.q_e0, w_T_m=world_marker_for(kin, kin.q_e0, E1_START_C_PSI_M))
    h = loop.run(6.0)
    assert np.all(np.isfinite(h.q_dot_d))
    assert np.all(h.q >= kin.lower - 1e-9) and np.all(h.q <= kin.upper + 1e-9)
    assert h.status[-1] == StatusCode.LIMIT
    assert np.max(np.abs(h.q_dot_d[-1])) < 1e-3  # it has come to rest ...
    assert position_norm(h.c_psi_err)[-1] > 0.05  # ... short of the (unreachable) goal


class _Blackout:
    """A controller wrapper whose estimates are invalid between t0 and t1."""

    def __init__(self, ctrl, t0, t1):
        self.ctrl, self.t0, self.t1 = ctrl, t0, t1

    def step(self, c_T_m, stamp, goal, q, w_R_c, w_J_c, **kw):
        if self.t0 <= stamp < self.t1:
            kw["valid"] = False
        return self.ctrl.step(c_T_m, stamp, goal, q, w_R_c, w_J_c, **kw)


def test_lost_target_mid_run_holds_the_arm_then_resumes(kin):
    q0, w_T_m = e1_setup(kin)
    loop = KinematicLoop(_Blackout(controller(kin), 1.0, 2.0), kin, q0=q0, w_T_m=w_T_m, latency=0.0)
    h = loop.run(8.0)
    lost = (h.t >= 1.0) & (h.t < 2.0)
    assert np.all(h.status[lost] == StatusCode.HOLDING_LOST_TARGET)
    held = (h.t >= 1.0 + 1 / 30 + 1e-9) & (h.t < 2.0)
    assert np.ptp(h.q[held], axis=0).max() < 1e-12  # not a joint moved while holding
    assert position_norm(h.c_psi_err)[-1] < 1e-3  # and it got there afterwards


def test_null_space_motion_does_not_move_the_hand(kin):
    c = controller(kin, null_space_gain=1.0)
    q = kin.q_e0.copy()
    q[2] = kin.upper[2] - 0.2  # S3 close to its limit (S3 takes part in the arm's self-motion; E1 does not)
    from vs_servo.goals import ConstantGoal

    g = ConstantGoal(P.E1_GOAL_C_PSI_M).sample(0.0)
    w_T_c = kin.w_T_c(q)
    r = c.step(g.cd_T_m, 0.0, g, q, w_T_c.rotation, kin.w_J_c(q))  # at the goal: only the null-space term
    assert np.linalg.norm(r.q_dot_d) > 1e-2 and r.q_dot_d[2] < 0  # S3 pulled back from its limit
    assert np.linalg.norm(kin.w_J_c(q) @ r.q_dot_d) < 1e-9  # with the hand at rest


def test_e2_sinusoid_is_tracked(kin):
    q0 = kin.q_e0
    w_T_m = world_marker_for(kin, q0, [0.0, 0.070, 1.300, 0.0, 0.0, 0.0])  # E2 start: the goal at t = 0
    loop = KinematicLoop(controller(kin), kin, q0=q0, w_T_m=w_T_m, goal=SinusoidGoal(0.1, 20.0, 0.070, 1.300))
    h = loop.run(20.0)
    rms = np.sqrt(np.mean(h.e0_dpsi**2, axis=0))
    # a P law lags a moving goal by about |ẋ_goal| / K_Pp: 0.1·2π/20 / 1.2 ≈ 26 mm at most
    assert 0.005 < rms[0] < 0.03 and rms[1] < 1e-3 and rms[2] < 1e-3 and np.all(rms[3:] < 1e-3)
    assert np.all(h.status == StatusCode.TRACKING)


def test_e3_turning_target_is_followed(kin):
    # E3's marker on the robot (ᴿT_M, Eq. 20) turning by θ = 8° sin(2πt/40 s) (Eq. 21) after 10 s; the robot
    # at x = 1.518 m so that the goal is within reach (at the scenario's 1.938 m it is not, see the README).
    import pinocchio as pin

    from vs_interfaces.contract import R_T_M

    def w_T_m(t):
        th = np.radians(8.0) * np.sin(2 * np.pi * max(t - 10.0, 0.0) / 40.0)
        return pin.SE3(pin.exp3(np.array([0.0, 0.0, th])), np.array([1.518, 0.0, 0.0])) * pin.SE3(R_T_M)

    h = KinematicLoop(controller(kin), kin, q0=kin.q_e0, w_T_m=w_T_m).run(30.0)
    moving = h.t > 10.0
    rms = np.sqrt(np.mean(h.e0_dpsi[moving] ** 2, axis=0))
    assert np.all(h.status == StatusCode.TRACKING)
    assert 1e-3 < rms[0] < 0.015 and rms[4] < 0.01  # it lags the turn (x, ε2) by a few mm / 0.006 ...
    assert np.max(np.abs(h.e0_dpsi[moving, 0])) < 0.03  # ... and follows it (the desired hand swings ±0.17 m)
