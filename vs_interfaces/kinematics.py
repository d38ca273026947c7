"""PA-10 kinematics of the hand/camera frame Σ_C, on Pinocchio (no rclpy).

The robot description is the suite's one URDF, ``vs_interfaces/robot/pa10.urdf`` (the same file vs_sim
loads into PyBullet). ``ArmKinematics`` gives ʷT_C(q) and the 6x7 geometric Jacobian ʷJ_C(q) with rows
[linear; angular], both expressed in Σ_W (Pinocchio ``LOCAL_WORLD_ALIGNED``: the linear rows are the
velocity of Σ_C's origin), plus the joint limits read from the URDF.

``Q_E0`` (``contract.Q_E0``, imported here) is the joint configuration whose Σ_C is the paper's initial hand pose
ʷT_E0 (Eq. 15, ``contract.W_T_E0``), solved once with ``ArmKinematics.solve_ik`` and hard-coded (a unit test
checks FK(Q_E0) = ʷT_E0 to 1e-6 and that the solver still finds it).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike

from .contract import FRAME_CAMERA, FRAME_CAMERA_LEFT, FRAME_CAMERA_RIGHT, JOINT_NAMES, N_JOINTS, Q_E0
from .robot import PA10_URDF

#: Motor (rotor) inertia referred to each joint, 50:1 gearing [kg m²] (PA10.md). Not in the URDF (it has
#: no field for it); vs_sim adds it in its motor model, Pinocchio users may set ``model.armature``.
ARMATURE = np.array([0.75, 0.75, 0.2125, 0.2125, 0.00575, 0.00575, 0.00575])

#: Initial guess that selects the natural elbow-up solution for ʷT_E0 (whole arm in the x-z plane of Σ_W).
Q_E0_GUESS = np.array([0.0, 0.75, 0.0, 1.2, 0.0, -0.4, -np.pi / 2])


def urdf_path() -> str:
    """Absolute path of the suite's PA-10 URDF."""
    return PA10_URDF


_default_urdf_path = urdf_path


class ArmKinematics:
    """Forward kinematics and the geometric Jacobian of Σ_C (and of any other URDF frame)."""

    def __init__(self, urdf_path: str | None = None):
        self.urdf = urdf_path or _default_urdf_path()
        self.model = pin.buildModelFromUrdf(self.urdf)
        self.data = self.model.createData()
        names = tuple(self.model.names[1:])
        if names != JOINT_NAMES:
            raise ValueError(f"URDF {self.urdf} joints {names} differ from contract.JOINT_NAMES {JOINT_NAMES}")
        self.camera_frame = self.frame_id(FRAME_CAMERA)
        self.left_frame = self.frame_id(FRAME_CAMERA_LEFT)
        self.right_frame = self.frame_id(FRAME_CAMERA_RIGHT)
        self.flange_frame = self.frame_id("flange")
        self.lower = np.array(self.model.lowerPositionLimit, dtype=float)
        self.upper = np.array(self.model.upperPositionLimit, dtype=float)
        self.velocity_limits = np.array(self.model.velocityLimit, dtype=float)
        self.effort_limits = np.array(self.model.effortLimit, dtype=float)
        self.q_e0 = Q_E0.copy()

    def frame_id(self, name: str) -> int:
        if not self.model.existFrame(name):
            raise ValueError(f"URDF {self.urdf} has no frame {name!r}")
        return int(self.model.getFrameId(name))

    def _fid(self, frame: int | str | None) -> int:
        if frame is None:
            return self.camera_frame
        return self.frame_id(frame) if isinstance(frame, str) else int(frame)

    def check_q(self, q: ArrayLike) -> np.ndarray:
        """``q`` as a (7,) float array; raises ``ValueError`` for a wrong length or non-finite values."""
        q_arr: np.ndarray = np.asarray(q, dtype=float).reshape(-1)
        if q_arr.shape != (N_JOINTS,):
            raise ValueError(f"q must have {N_JOINTS} joint angles, got {q_arr.shape[0]}")
        if not np.all(np.isfinite(q_arr)):
            raise ValueError(f"q is not finite: {q_arr.tolist()}")
        return q_arr

    def w_T_frame(self, q: ArrayLike, frame: int | str | None = None) -> pin.SE3:
        """Any URDF frame (default Σ_C) in Σ_W."""
        pin.framesForwardKinematics(self.model, self.data, self.check_q(q))
        return pin.SE3(self.data.oMf[self._fid(frame)])

    def w_T_c(self, q: ArrayLike) -> pin.SE3:
        """Σ_C (hand = camera frame) in Σ_W."""
        return self.w_T_frame(q, self.camera_frame)

    def w_J_frame(self, q: ArrayLike, frame: int | str | None = None) -> np.ndarray:
        """6x7 geometric Jacobian of a frame, rows [linear; angular], in Σ_W (LOCAL_WORLD_ALIGNED)."""
        J = pin.computeFrameJacobian(self.model, self.data, self.check_q(q), self._fid(frame), pin.LOCAL_WORLD_ALIGNED)
        return np.array(J)

    def w_J_c(self, q: ArrayLike) -> np.ndarray:
        """6x7 geometric Jacobian of Σ_C in Σ_W, rows [linear velocity of Σ_C's origin; angular velocity]."""
        return self.w_J_frame(q, self.camera_frame)

    def within_limits(self, q: ArrayLike, margin: float = 0.0) -> bool:
        q_arr = self.check_q(q)
        return bool(np.all(q_arr >= self.lower + margin) and np.all(q_arr <= self.upper - margin))

    def solve_ik(
        self,
        w_T_target: pin.SE3,
        q_init: ArrayLike | None = None,
        *,
        frame: int | str | None = None,
        tol: float = 1e-12,
        max_iter: int = 400,
        damping: float = 1e-10,
        null_gain: float = 0.2,
    ) -> np.ndarray:
        """Closed-loop IK (damped least squares on the SE(3) log error) for ``frame`` (default Σ_C).

        The redundant DoF is pulled towards ``q_init`` (default ``Q_E0``) in the Jacobian's null space, so
        the solution is the one next to the guess; joint limits are respected by clipping. Raises
        ``ValueError`` if the residual does not reach ``tol`` (e.g. an unreachable target).
        """
        from .se3 import as_se3

        target = as_se3(w_T_target)
        fid = self._fid(frame)
        q0 = self.q_e0.copy() if q_init is None else self.check_q(q_init).copy()
        q = q0.copy()
        err = np.inf
        # Phase 1 (first half of the iterations) converges while pulling the redundancy towards q_init;
        # phase 2 polishes without the pull (a damped pseudo-inverse leaks a little of it into the task).
        for it in range(max_iter):
            pin.framesForwardKinematics(self.model, self.data, q)
            iMd = self.data.oMf[fid].actInv(target)
            e = pin.log6(iMd).vector  # error twist, in the current frame
            err = float(np.linalg.norm(e))
            polish = it >= max_iter // 2
            if err < tol and polish:
                break
            J = pin.Jlog6(iMd.inverse()) @ pin.computeFrameJacobian(self.model, self.data, q, fid, pin.LOCAL)
            J_pinv = J.T @ np.linalg.inv(J @ J.T + damping * np.eye(6))
            dq = J_pinv @ e
            if not polish:
                dq = dq + (np.eye(N_JOINTS) - J_pinv @ J) @ (null_gain * (q0 - q))
            q = np.clip(q + dq, self.lower, self.upper)
        if err > tol:
            raise ValueError(f"IK did not converge (residual {err:.3g}) for target\n{target}")
        return q


_URDF_ARM: list[ArmKinematics] = []


def urdf_arm() -> ArmKinematics:
    """The suite's PA-10 model of the URDF, built once per process: what a node's settings read at start (the joint
    and velocity limits, the start hand pose the still marker is placed from). A loop that computes with it on its
    own builds its own ``ArmKinematics``."""
    if not _URDF_ARM:
        _URDF_ARM.append(ArmKinematics())
    return _URDF_ARM[0]
