"""vs_interfaces.plausibility: the checks of well-formed messages that cannot be true, shared by the nodes."""

import numpy as np
import pinocchio as pin
import pytest

from vs_interfaces import plausibility as P
from vs_interfaces.contract import FRAME_CAMERA, JOINT_NAMES
from vs_interfaces.kinematics import ArmKinematics


def pose(x, y, z) -> pin.SE3:
    return pin.SE3(np.eye(3), np.array([x, y, z], float))


def test_frame_id():
    P.check_frame_id("", FRAME_CAMERA, "PoseEstimate")
    P.check_frame_id(FRAME_CAMERA, FRAME_CAMERA, "PoseEstimate")
    with pytest.raises(ValueError, match=r"PoseEstimate.header.frame_id is 'world', expected 'camera' \(c_T_m\)"):
        P.check_frame_id("world", FRAME_CAMERA, "PoseEstimate", meaning="c_T_m")


def test_stamps():
    P.check_stamp_not_negative(0, "PoseStamped")
    with pytest.raises(ValueError, match="negative"):
        P.check_stamp_not_negative(-1, "PoseStamped")
    P.check_nanosec(999_999_999, "Clock.clock")
    for bad in (-1, 1_000_000_000):
        with pytest.raises(ValueError, match=r"Clock.clock.nanosec .* is not in \[0, 1e9\)"):
            P.check_nanosec(bad, "Clock.clock")
    now = 5_000_000_000
    P.check_not_future(now + P.FUTURE_STAMP_TOLERANCE_NS, now, "left image")  # exactly the tolerance: fine
    with pytest.raises(ValueError, match="ahead of the clock"):
        P.check_not_future(now + P.FUTURE_STAMP_TOLERANCE_NS + 1, now, "left image")
    P.check_not_future(10**18, 0, "left image")  # the clock has not started: no check


def test_marker_poses():
    P.check_marker_in_camera(pose(0.0, 0.01, 0.9), "PoseEstimate.pose")
    with pytest.raises(ValueError, match="behind the camera"):
        P.check_marker_in_camera(pose(0.0, 0.0, -1.0), "PoseEstimate.pose")
    with pytest.raises(ValueError, match="behind the camera"):
        P.check_marker_in_camera(pose(0.0, 0.0, 0.0), "PoseEstimate.pose")
    with pytest.raises(ValueError, match=r"from the camera \(> 10 m\)"):
        P.check_marker_in_camera(pose(0.0, 0.0, 10.01), "PoseEstimate.pose")
    P.check_marker_in_world(pose(1.5, 0.0, 0.4))
    with pytest.raises(ValueError, match=r"from the world origin \(> 100 m\)"):
        P.check_marker_in_world(pose(0.0, 100.5, 0.0))


def test_joint_state_against_the_arm():
    kin = ArmKinematics()
    lo, hi, vmax = kin.lower, kin.upper, kin.velocity_limits
    mid = (lo + hi) / 2
    P.check_joint_state(mid, np.zeros(7), lo, hi, vmax, JOINT_NAMES)
    P.check_joint_state(hi + 0.49, None, lo, hi, vmax, JOINT_NAMES)  # within the slack
    beyond = mid.copy()
    beyond[3] = lo[3] - 0.6
    with pytest.raises(ValueError, match=r"beyond the joint limits by more than 0.5 rad \(\['E1'\]\)"):
        P.check_joint_state(beyond, None, lo, hi, vmax, JOINT_NAMES)
    with pytest.raises(ValueError, match="exceeds 10 x the joint velocity limits"):
        P.check_joint_state(mid, 10.01 * vmax, lo, hi, vmax, JOINT_NAMES)


def test_clock_guard_trusts_only_plausible_clocks():
    g = P.ClockGuard(max_jump_ns=300 * 1_000_000_000)
    assert g.now_ns == 0 and not g.started
    assert g.accept(1, 500) == 1_000_000_500 and g.now_ns == 1_000_000_500
    for sec, nanosec, what in (
        (-1, 0, "negative"),
        (-(2**31), 0, "negative"),
        (2, 1_000_000_000, "nanosec"),
        (2, 2**32 - 1, "nanosec"),
        (2**31 - 1, 0, "ahead"),
        (302, 0, "ahead"),
    ):
        with pytest.raises(ValueError, match=what):
            g.accept(sec, nanosec)
        assert g.now_ns == 1_000_000_500  # nothing changed
    assert g.accept(300, 0) == 300 * 1_000_000_000  # 299 s ahead: within the bound
    assert g.accept(0, 0) == 0 and g.backwards == 1  # a restarted sim
