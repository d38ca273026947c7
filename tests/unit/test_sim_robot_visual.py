"""vs_sim draws the mobile robot under the marker it carries: ʷT_R = ʷT_M ᴿT_M⁻¹ (Eq. 25), visual only."""

import numpy as np
import pinocchio as pin
import pybullet as p

from vs_interfaces.contract import R_T_M
from vs_interfaces.se3 import as_se3
from vs_sim.world import SimWorld


def test_robot_visual_follows_the_marker_and_does_not_collide():
    world = SimWorld(1200.0, robot_visual=True)
    try:
        w_T_r = pin.SE3(pin.utils.rotate("z", 0.1), np.array([1.5, 0.05, 0.0]))
        world.set_marker(w_T_r * as_se3(R_T_M))
        pos, quat = p.getBasePositionAndOrientation(world.robot, physicsClientId=world.client)
        got = pin.XYZQUATToSE3(np.array(list(pos) + list(quat)))
        assert got.isApprox(w_T_r, 1e-6)
        # visual only: standing on (in) the floor, it makes no contact with anything
        for _ in range(10):
            world.step(*world.state(), world.holding_torque(world.state()[0]))
        assert not p.getContactPoints(bodyA=world.robot, physicsClientId=world.client)
    finally:
        world.close()


def test_no_robot_by_default():
    world = SimWorld(1200.0)
    try:
        assert world.robot is None
    finally:
        world.close()
