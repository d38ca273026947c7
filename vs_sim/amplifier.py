"""The PA-10 servo amplifier (Eq. 13) and the motor model behind it (no rclpy).

``ServoAmplifier`` is the amplifier's own hardware velocity loop,

    τ = K_SP (q̇_d − q̇) + K_SI ∫ (q̇_d − q̇) dt                                    # Eq. (13)

clamped to the joint effort caps, with anti-windup (conditional integration: the integral is frozen while the
output is saturated in the direction the error would push it, and the integral term alone never exceeds the
cap). The paper's Table 1 gives K_SP = [3200 3200 1400 1400 1000 1000 1000] and K_SI = [1362 1362 596 596 596
426 426] in unstated hardware-amplifier units. Here they are the default *shape*, scaled for the simulated
motors by each joint's reflected rotor inertia I_a (the amplifier drives the motor; 50:1 gearing):

    K_SP,i [N·m·s/rad] = kp_scale · K_SP,table,i · I_a,i
    K_SI,i [N·m/rad]   = ki_scale · K_SI,table,i · I_a,i

so kp_scale · K_SP,table,i is the loop's bandwidth [rad/s] on the bare rotor. Defaults (the parameters'
``DEFAULT_KP_SCALE`` = 0.35, ``DEFAULT_KI_SCALE`` = 12 in ``params``; tests/unit/test_sim_amplifier.py measures the
step responses):

* kp_scale = 0.35 keeps K_SP,i · dt / I_a,i < 1 at the 1200 Hz physics step for every joint (0.93 for S1/S2),
  so no joint's explicit velocity loop can ring at the step rate in any configuration (the link inertia only
  adds to I_a). K_SP = [840 840 104 104 2.0 2.0 2.0] N·m·s/rad.
* ki_scale = 12 makes each PI loop about critically damped or better at ʷT_E0 (ζ ≈ 1.0 for E1 and W1, more
  for the others): K_SI = [12258 12258 1520 1520 41 29 29] N·m/rad. Because ∫(q̇_d − q̇)dt is the position
  lag behind the integrated command, K_SI is also the joints' holding stiffness.

``MotorModel`` adds the motors' reflected rotor inertia (armature, ``vs_interfaces.kinematics.ARMATURE``,
not expressible in URDF and absent from PyBullet) to the simulated dynamics: for a motor torque τ it returns
the joint torque to hand to PyBullet, τ_j = τ − I_a q̈ with q̈ from Pinocchio's ABA on the same URDF with
``model.armature = I_a``, i.e. (M + I_a) q̈ + h = τ; PyBullet then integrates M q̈ + h = τ_j, which is the
same motion.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike

from .params import DEFAULT_KI_SCALE, DEFAULT_KP_SCALE

#: Table 1 of the paper (joints L1..L7 = S1..W2), hardware-amplifier units.
K_SP_TABLE = np.array([3200.0, 3200.0, 1400.0, 1400.0, 1000.0, 1000.0, 1000.0])
K_SI_TABLE = np.array([1362.0, 1362.0, 596.0, 596.0, 596.0, 426.0, 426.0])


def scaled_gains(
    armature: ArrayLike,
    kp_scale: float = DEFAULT_KP_SCALE,
    ki_scale: float = DEFAULT_KI_SCALE,
    kp_table: ArrayLike = K_SP_TABLE,
    ki_table: ArrayLike = K_SI_TABLE,
) -> tuple[np.ndarray, np.ndarray]:
    """(K_SP [N·m·s/rad], K_SI [N·m/rad]) from Table 1's shape, the rotor inertias and the two scales."""
    ia = np.asarray(armature, dtype=float)
    kp_t, ki_t = np.asarray(kp_table, dtype=float), np.asarray(ki_table, dtype=float)
    for name, v in (("kp_scale", kp_scale), ("ki_scale", ki_scale)):
        if not (np.isfinite(v) and v >= 0):
            raise ValueError(f"amplifier {name} must be a finite number >= 0, got {v}")
    if kp_t.shape != ia.shape or ki_t.shape != ia.shape:
        raise ValueError(f"amplifier gain tables need {ia.size} values, got {kp_t.size} and {ki_t.size}")
    if np.any(kp_t <= 0) or np.any(ki_t < 0) or np.any(ia <= 0) or kp_scale <= 0:
        raise ValueError("K_SP table, rotor inertias and kp_scale must be > 0; K_SI table must be >= 0")
    return kp_scale * kp_t * ia, ki_scale * ki_t * ia


class ServoAmplifier:
    """Eq. (13) per joint, at a fixed step ``dt``; state: the integral ∫(q̇_d − q̇)dt [rad]."""

    def __init__(self, kp: ArrayLike, ki: ArrayLike, effort_limits: ArrayLike, dt: float):
        self.kp = np.asarray(kp, dtype=float)
        self.ki = np.asarray(ki, dtype=float)
        self.caps = np.asarray(effort_limits, dtype=float)
        if not (self.kp.shape == self.ki.shape == self.caps.shape):
            raise ValueError("kp, ki and effort_limits must have the same length")
        if np.any(self.kp <= 0) or np.any(self.ki < 0) or np.any(self.caps <= 0):
            raise ValueError("need kp > 0, ki >= 0 and effort caps > 0")
        if not (np.isfinite(dt) and dt > 0):
            raise ValueError(f"dt must be > 0, got {dt}")
        self.dt = float(dt)
        self.integral = np.zeros_like(self.kp)
        # the integral term alone may hold at most the cap (anti-windup bound)
        with np.errstate(divide="ignore"):
            self._i_max = np.where(self.ki > 0, self.caps / np.where(self.ki > 0, self.ki, 1.0), 0.0)

    def reset(self, holding_torque: ArrayLike | None = None) -> None:
        """Zero the integral, or preload it so that the output is ``holding_torque`` at zero error (the
        amplifier is switched on holding the arm still, e.g. against gravity, as when brakes are released)."""
        if holding_torque is None:
            self.integral[:] = 0.0
            return
        tau = np.clip(np.asarray(holding_torque, dtype=float), -self.caps, self.caps)
        self.integral = np.clip(
            np.divide(tau, self.ki, out=np.zeros_like(tau), where=self.ki > 0), -self._i_max, self._i_max
        )

    def torque(self, q_dot_d: ArrayLike, q_dot: ArrayLike) -> np.ndarray:
        """One step: the motor torque for the commanded q̇_d and the measured q̇ (clamped to the caps)."""
        e = np.asarray(q_dot_d, dtype=float) - np.asarray(q_dot, dtype=float)
        candidate = np.clip(self.integral + e * self.dt, -self._i_max, self._i_max)
        tau_free = self.kp * e + self.ki * candidate  # Eq. (13)
        saturated = np.abs(tau_free) > self.caps
        # conditional integration: freeze the integral where the output saturates in the error's direction
        freeze = saturated & (np.sign(tau_free) == np.sign(e))
        self.integral = np.where(freeze, self.integral, candidate)
        return np.asarray(np.clip(self.kp * e + self.ki * self.integral, -self.caps, self.caps), dtype=float)


class MotorModel:
    """Reflected rotor inertia (armature) on top of the rigid-body dynamics simulated by PyBullet."""

    def __init__(self, model: pin.Model, armature: ArrayLike):
        armature = np.asarray(armature, dtype=float)
        if armature.shape != (model.nv,) or np.any(armature < 0) or not np.all(np.isfinite(armature)):
            raise ValueError(f"armature must be {model.nv} finite values >= 0")
        self.armature = armature
        self.model = model.copy()
        self.model.armature = armature.copy()
        self.data = self.model.createData()
        self._plain = model.createData()

    def joint_torque(self, q: ArrayLike, q_dot: ArrayLike, tau_motor: ArrayLike) -> np.ndarray:
        """τ_j = τ − I_a q̈ with (M + I_a) q̈ + h = τ."""
        tau = np.asarray(tau_motor, dtype=float)
        if not np.any(self.armature):
            return tau
        q_ddot = pin.aba(self.model, self.data, q, q_dot, tau)
        return np.asarray(tau - self.armature * q_ddot, dtype=float)

    def gravity(self, q: ArrayLike) -> np.ndarray:
        """Torque that holds the arm still at q (the armature plays no role at rest)."""
        return np.array(pin.computeGeneralizedGravity(self.model, self.data, np.asarray(q, dtype=float)))
