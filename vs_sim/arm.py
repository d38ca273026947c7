"""The PA-10 as a PyBullet multibody (no rclpy): loading, joint state, torque input, link frames.

The URDF is the suite's one file (``vs_interfaces.kinematics.urdf_path()``), loaded with
``URDF_USE_INERTIA_FROM_FILE`` (otherwise PyBullet would recompute inertias from the collision shapes),
a fixed base at the origin of Σ_W, no self-collision. PyBullet's default joint motors are disabled and its
default link damping (0.04) is set to zero, so the servo amplifier's torque (Eq. 13) and gravity are the
only joint-level forces.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pybullet as p

from vs_interfaces.contract import JOINT_NAMES, N_JOINTS
from vs_interfaces.kinematics import urdf_path as default_urdf_path


class PyBulletArm:
    def __init__(self, client: int, urdf_path: str | None = None):
        self.client = client
        self.urdf = urdf_path or default_urdf_path()
        self.body = p.loadURDF(
            self.urdf,
            basePosition=[0, 0, 0],
            useFixedBase=True,
            flags=p.URDF_USE_INERTIA_FROM_FILE,
            physicsClientId=client,
        )
        self.link_index: dict[str, int] = {}
        joint_index: dict[str, int] = {}
        for i in range(p.getNumJoints(self.body, physicsClientId=client)):
            info = p.getJointInfo(self.body, i, physicsClientId=client)
            joint_index[info[1].decode()] = i
            self.link_index[info[12].decode()] = i
        missing = [n for n in JOINT_NAMES if n not in joint_index]
        if missing:
            raise ValueError(f"URDF {self.urdf} lacks joints {missing}")
        self.joints = [joint_index[n] for n in JOINT_NAMES]
        # zero PyBullet's default link damping and disable the default velocity motors (torque control)
        for i in [-1, *self.link_index.values()]:
            p.changeDynamics(
                self.body, i, linearDamping=0.0, angularDamping=0.0, jointDamping=0.0, physicsClientId=client
            )
        p.setJointMotorControlArray(
            self.body, self.joints, p.VELOCITY_CONTROL, forces=[0.0] * N_JOINTS, physicsClientId=client
        )

    def reset(self, q, q_dot=None) -> None:
        q = np.asarray(q, dtype=float)
        q_dot = np.zeros(N_JOINTS) if q_dot is None else np.asarray(q_dot, dtype=float)
        for j, qi, vi in zip(self.joints, q, q_dot):
            p.resetJointState(self.body, j, float(qi), float(vi), physicsClientId=self.client)

    def state(self) -> tuple[np.ndarray, np.ndarray]:
        """(q, q̇) of the seven joints."""
        s = p.getJointStates(self.body, self.joints, physicsClientId=self.client)
        return np.array([x[0] for x in s]), np.array([x[1] for x in s])

    def apply_torque(self, tau) -> None:
        p.setJointMotorControlArray(
            self.body, self.joints, p.TORQUE_CONTROL, forces=[float(t) for t in tau], physicsClientId=self.client
        )

    def link_pose(self, name: str) -> pin.SE3:
        """The URDF frame of link ``name`` in Σ_W, as PyBullet simulates it."""
        s = p.getLinkState(self.body, self.link_index[name], computeForwardKinematics=True, physicsClientId=self.client)
        return pin.XYZQUATToSE3(np.concatenate([s[4], s[5]]))

    def link_jacobian(self, name: str, q) -> np.ndarray:
        """6x7 geometric Jacobian of the URDF frame origin of ``name`` in Σ_W, rows [linear; angular].

        Measured with PyBullet 3.2.7 (tests/unit/test_kinematics.py): ``calculateJacobian``'s
        ``localPosition`` is taken relative to the URDF link frame, not to the centre of mass (whatever the
        quick-start guide suggests), so the frame origin is ``[0, 0, 0]``."""
        zeros = [0.0] * N_JOINTS
        lin, ang = p.calculateJacobian(
            self.body,
            self.link_index[name],
            [0.0, 0.0, 0.0],
            [float(v) for v in q],
            zeros,
            zeros,
            physicsClientId=self.client,
        )
        return np.vstack([np.array(lin), np.array(ang)])

    def mass_matrix(self, q) -> np.ndarray:
        return np.array(p.calculateMassMatrix(self.body, [float(v) for v in q], physicsClientId=self.client))

    def inverse_dynamics(self, q, q_dot, q_ddot) -> np.ndarray:
        f = lambda a: [float(v) for v in a]  # noqa: E731
        return np.array(p.calculateInverseDynamics(self.body, f(q), f(q_dot), f(q_ddot), physicsClientId=self.client))
