"""The simulated world (no rclpy): the PA-10 on its base at Σ_W's origin, the floor, the 3-D marker.

One PyBullet DIRECT client at a fixed physics step, gravity on. The arm is driven only through the servo
amplifier's motor torque (``vs_sim.amplifier``) and its motor model (armature); the marker is a visual-only
body that is placed, not simulated; the stereo head renders from the ``camera`` link as PyBullet moves it,
so any vibration of the hand shows in the images.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pybullet as p

from vs_interfaces.contract import FRAME_CAMERA, MARKER_BALLS, R_T_M
from vs_interfaces.kinematics import ARMATURE, ArmKinematics
from vs_interfaces.robot import MOBILE_ROBOT_URDF
from vs_interfaces.se3 import as_se3

from .amplifier import MotorModel
from .arm import PyBulletArm
from .params import HIDE_TARGETS
from .scene import add_environment, add_marker, set_body_pose

#: Where the marker is parked when it must not be seen (no pose known yet): far below the floor.
HIDDEN_POSE = pin.SE3(np.eye(3), np.array([0.0, 0.0, -50.0]))


class SimWorld:
    def __init__(
        self,
        physics_rate: float,
        *,
        gravity: bool = True,
        rods: bool = True,
        room: bool = False,
        armature=ARMATURE,
        urdf_path: str | None = None,
        robot_visual: bool = False,
        floor: str = "tiled",
    ):
        if not (np.isfinite(physics_rate) and physics_rate > 0):
            raise ValueError(f"physics_rate must be > 0 Hz, got {physics_rate}")
        self.dt = 1.0 / physics_rate
        self.client = p.connect(p.DIRECT)
        p.resetSimulation(physicsClientId=self.client)
        p.setPhysicsEngineParameter(fixedTimeStep=self.dt, deterministicOverlappingPairs=1, physicsClientId=self.client)
        p.setGravity(0.0, 0.0, -9.81 if gravity else 0.0, physicsClientId=self.client)
        self.kinematics = ArmKinematics(urdf_path)
        self.arm = PyBulletArm(self.client, self.kinematics.urdf)
        self.floor = add_environment(self.client, room=room, floor=floor)
        self.marker = add_marker(self.client, rods=rods)
        # link -> rgba of every visual of the marker (to hide by alpha 0, which TinyRenderer honours)
        self._marker_rgba = {d[1]: tuple(d[7]) for d in p.getVisualShapeData(self.marker, physicsClientId=self.client)}
        per_ball = 2 if rods else 1  # add_marker: ball, then its rod, per ball
        self._ball_links = {name: i * per_ball for i, name in enumerate(MARKER_BALLS)}
        self._hidden_target: str | None = None
        self.motor = MotorModel(self.kinematics.model, armature)
        if not gravity:
            self.motor.model.gravity = pin.Motion.Zero()
        self.w_T_m = HIDDEN_POSE
        set_body_pose(self.client, self.marker, HIDDEN_POSE)
        # the two-wheeled robot that carries the marker (E3), drawn only: no collision, no dynamics here (its
        # own node simulates it); placed from the marker pose it carries, ʷT_R = ʷT_M ᴿT_M⁻¹ (Eq. 25)
        self.robot = self._add_robot_visual() if robot_visual else None
        self._m_T_r = as_se3(R_T_M).inverse()
        if self.robot is not None:
            set_body_pose(self.client, self.robot, HIDDEN_POSE)

    def _add_robot_visual(self) -> int:
        body = p.loadURDF(MOBILE_ROBOT_URDF, useFixedBase=True, physicsClientId=self.client)
        for link in range(-1, p.getNumJoints(body, physicsClientId=self.client)):
            p.setCollisionFilterGroupMask(body, link, 0, 0, physicsClientId=self.client)
        return body

    def reset(self, q, q_dot=None) -> None:
        self.arm.reset(q, q_dot)

    def state(self) -> tuple[np.ndarray, np.ndarray]:
        return self.arm.state()

    def holding_torque(self, q) -> np.ndarray:
        """Motor torque that holds the arm still at q (gravity)."""
        return self.motor.gravity(q)

    def step(self, q, q_dot, tau_motor) -> None:
        """Apply the motor torque (through the motor model) for one physics step."""
        self.arm.apply_torque(self.motor.joint_torque(q, q_dot, tau_motor))
        p.stepSimulation(physicsClientId=self.client)

    def w_T_c(self) -> pin.SE3:
        """The true hand/camera pose ʷT_C, as PyBullet simulates it."""
        return self.arm.link_pose(FRAME_CAMERA)

    def set_marker(self, w_T_m) -> None:
        self.w_T_m = as_se3(w_T_m)
        set_body_pose(self.client, self.marker, self.w_T_m)
        if self.robot is not None:
            set_body_pose(self.client, self.robot, self.w_T_m * self._m_T_r)

    def hide_marker(self) -> None:
        self.set_marker(HIDDEN_POSE)

    def set_marker_visibility(self, hidden: str | None) -> None:
        """Draw everything (None), or not the whole marker ("marker") or one ball ("red", "green", "blue"):
        an occlusion, the marker stays where it is (its ground truth is still published)."""
        if hidden == self._hidden_target:
            return
        if hidden is not None and hidden not in HIDE_TARGETS:
            raise ValueError(f"hide target must be one of {HIDE_TARGETS}, got {hidden!r}")
        for link, rgba in self._marker_rgba.items():
            off = hidden == "marker" or (hidden is not None and hidden != "marker" and link == self._ball_links[hidden])
            p.changeVisualShape(
                self.marker, link, rgbaColor=[*rgba[:3], 0.0 if off else rgba[3]], physicsClientId=self.client
            )
        self._hidden_target = hidden

    @property
    def marker_hidden(self) -> bool:
        return bool(np.allclose(self.w_T_m.translation, HIDDEN_POSE.translation))

    def close(self) -> None:
        if self.client is not None and p.isConnected(self.client):
            p.disconnect(self.client)
        self.client = None
