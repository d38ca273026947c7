"""The mobile robot's own PyBullet world: a floor with friction and the robot of ``mobile_robot.urdf``
(no rclpy).

The world has its own DIRECT connection (independent of vs_sim's process and world). The wheel motors are
PyBullet velocity motors with a torque limit: the robot's "hardware" speed loop, which takes rim speeds.
``reset()`` rebuilds everything from scratch (``resetSimulation``), so a world that was reset replays a
fresh world bit for bit.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin
import pybullet as pb

from .drive import CASTER_LINK, URDF_PATH, WHEEL_JOINTS, WHEEL_LINKS, DriveGeometry
from .params import from_spec, spec_config


@dataclass(frozen=True)
@spec_config
class WorldConfig:
    time_step: float = 0.001  # [s] fixed physics step
    floor_friction: float = from_spec()  # Coulomb μ of the floor; Bullet multiplies it with each link's μ
    wheel_friction: float = 1.0  # μ of the tyres (combined with the floor: 0.8)
    caster_friction: float = 0.0  # the ball caster rolls freely: no friction
    wheel_max_torque: float = from_spec()  # [N·m] per wheel motor
    gravity: float = 9.81  # [m/s²]

    def validate(self) -> WorldConfig:
        # floor_friction, wheel_max_torque: params.SPECS, checked on construction; these are the world's own
        for name in ("time_step", "wheel_friction", "gravity"):
            v = getattr(self, name)
            if not (np.isfinite(v) and v > 0.0):
                raise ValueError(f"{name} must be > 0, got {v}")
        if not (np.isfinite(self.caster_friction) and self.caster_friction >= 0.0):
            raise ValueError(f"caster_friction must be >= 0, got {self.caster_friction}")
        return self


@dataclass(frozen=True)
class WheelState:
    position: np.ndarray  # [rad] (left, right)
    velocity: np.ndarray  # [rad/s]
    effort: np.ndarray  # [N·m] applied motor torque


class MobileWorld:
    """PyBullet DIRECT world with the floor and the robot placed at ʷT_R(0) (on the floor, yaw only)."""

    def __init__(self, config: WorldConfig, w_T_r0: pin.SE3, urdf_path: str = URDF_PATH):
        self.config = config.validate()
        self.urdf_path = urdf_path
        self.geometry = DriveGeometry.from_urdf(urdf_path)
        self.w_T_r0 = w_T_r0
        self._client = pb.connect(pb.DIRECT)
        self._robot = -1
        self.reset()

    # --- building -------------------------------------------------------------------------------------
    def reset(self) -> None:
        c = self._client
        pb.resetSimulation(physicsClientId=c)
        pb.setGravity(0.0, 0.0, -self.config.gravity, physicsClientId=c)
        pb.setTimeStep(self.config.time_step, physicsClientId=c)
        # Run every solver iteration: with the default early exit (residual 1e-7) the velocity motors leave
        # the wheels creeping at ~1e-4 rad/s when commanded to stand still. Sorted contact pairs keep the
        # solver's order independent of memory layout (bit-identical runs across processes).
        pb.setPhysicsEngineParameter(solverResidualThreshold=0.0, deterministicOverlappingPairs=1, physicsClientId=c)
        floor_shape = pb.createCollisionShape(pb.GEOM_PLANE, physicsClientId=c)
        self._floor = pb.createMultiBody(0.0, floor_shape, physicsClientId=c)
        pb.changeDynamics(self._floor, -1, lateralFriction=self.config.floor_friction, physicsClientId=c)
        pos = self.w_T_r0.translation
        quat = pin.Quaternion(self.w_T_r0.rotation).coeffs()  # (x, y, z, w)
        self._robot = pb.loadURDF(
            self.urdf_path,
            basePosition=pos.tolist(),
            baseOrientation=quat.tolist(),
            flags=pb.URDF_USE_INERTIA_FROM_FILE,
            physicsClientId=c,
        )
        links = {
            pb.getJointInfo(self._robot, j, physicsClientId=c)[12].decode(): j
            for j in range(pb.getNumJoints(self._robot, physicsClientId=c))
        }
        joints = {
            pb.getJointInfo(self._robot, j, physicsClientId=c)[1].decode(): j
            for j in range(pb.getNumJoints(self._robot, physicsClientId=c))
        }
        self._wheels = [joints[n] for n in WHEEL_JOINTS]
        friction = {**dict.fromkeys(WHEEL_LINKS, self.config.wheel_friction), CASTER_LINK: self.config.caster_friction}
        for name, mu in friction.items():  # sliding friction only: the wheels roll on their joints
            pb.changeDynamics(
                self._robot,
                links[name],
                lateralFriction=mu,
                rollingFriction=0.0,
                spinningFriction=0.0,
                physicsClientId=c,
            )
        # the base's link frame (Σ_R) relative to its inertial frame, which PyBullet reports
        info = pb.getDynamicsInfo(self._robot, -1, physicsClientId=c)
        self._com_T_base = pin.XYZQUATToSE3(np.array([*info[3], *info[4]])).inverse()
        self.set_wheel_speeds(0.0, 0.0)

    def close(self) -> None:
        if self._client >= 0:
            pb.disconnect(physicsClientId=self._client)
            self._client = -1

    # --- hardware -------------------------------------------------------------------------------------
    def set_wheel_speeds(self, v_left: float, v_right: float) -> None:
        """Command rim speeds [m/s] to the two wheel motors (velocity loop with the torque limit)."""
        r = self.geometry.wheel_radius
        pb.setJointMotorControlArray(
            self._robot,
            self._wheels,
            pb.VELOCITY_CONTROL,
            targetVelocities=[v_left / r, v_right / r],
            forces=[self.config.wheel_max_torque] * 2,
            physicsClientId=self._client,
        )

    def step(self) -> None:
        pb.stepSimulation(physicsClientId=self._client)

    # --- sensing --------------------------------------------------------------------------------------
    def wheel_state(self) -> WheelState:
        states = pb.getJointStates(self._robot, self._wheels, physicsClientId=self._client)
        return WheelState(
            np.array([s[0] for s in states]), np.array([s[1] for s in states]), np.array([s[3] for s in states])
        )

    def w_T_r(self) -> pin.SE3:
        """Ground truth ʷT_R (the base's link frame, not its centre of mass)."""
        pos, quat = pb.getBasePositionAndOrientation(self._robot, physicsClientId=self._client)
        return pin.XYZQUATToSE3(np.array([*pos, *quat])) * self._com_T_base

    def base_velocity(self) -> tuple[np.ndarray, np.ndarray]:
        """Ground-truth linear velocity of the base's centre of mass and angular velocity, in Σ_W."""
        lin, ang = pb.getBaseVelocity(self._robot, physicsClientId=self._client)
        return np.array(lin), np.array(ang)
