"""The TF tree (vs_interfaces.tf_tree): the chains compose to the kinematics' poses; the TF types are the
standard ones (type hash checked against rosbags' independent Jazzy type store)."""

import json
import sys
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from vs_interfaces.contract import FRAME_CAMERA, FRAME_CAMERA_LEFT, FRAME_CAMERA_RIGHT, FRAME_WORLD, JOINT_NAMES
from vs_interfaces.kinematics import Q_E0, ArmKinematics, urdf_path
from vs_interfaces.tf_tree import (
    UrdfTree,
    arm_static_transforms,
    compose,
    marker_estimate_transform,
    mobile_static_transforms,
    odom_transform,
)
from vs_mobile_target.drive import URDF_PATH as MOBILE_URDF


@pytest.fixture(scope="module")
def arm():
    return UrdfTree(urdf_path())


def test_arm_tree_has_every_link_once(arm):
    tfs = arm_static_transforms(arm, 0.15) + arm.transforms(dict(zip(JOINT_NAMES, Q_E0)))
    children = [t.child for t in tfs]
    assert len(children) == len(set(children))
    assert set(children) >= {
        "base_link",
        "link1",
        "link7",
        "flange",
        FRAME_CAMERA,
        FRAME_CAMERA_LEFT,
        FRAME_CAMERA_RIGHT,
    }
    assert [j.name for j in arm.moving] == list(JOINT_NAMES)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_world_to_camera_chain_is_forward_kinematics(arm, seed):
    kin = ArmKinematics()
    q = np.random.default_rng(seed).uniform(kin.lower, kin.upper)
    tfs = arm_static_transforms(arm, 0.15) + arm.transforms(dict(zip(JOINT_NAMES, q)))
    for frame in (FRAME_CAMERA, FRAME_CAMERA_LEFT, FRAME_CAMERA_RIGHT, "link4"):
        T = compose(tfs, FRAME_WORLD, frame)
        ref = kin.w_T_frame(q, frame)
        assert np.allclose(T.homogeneous, ref.homogeneous, atol=1e-9), frame


def test_baseline_moves_the_optical_frames(arm):
    tfs = arm_static_transforms(arm, 0.40)
    left = compose(tfs, FRAME_CAMERA, FRAME_CAMERA_LEFT)
    right = compose(tfs, FRAME_CAMERA, FRAME_CAMERA_RIGHT)
    assert np.allclose(left.translation, [-0.2, 0, 0]) and np.allclose(right.translation, [0.2, 0, 0])
    assert np.allclose(left.rotation, np.eye(3))


def test_estimate_hangs_off_the_camera(arm):
    c_T_m = pin.SE3(pin.rpy.rpyToMatrix(0.1, -0.2, 0.3), np.array([0.01, -0.02, 0.6]))
    tfs = (
        arm_static_transforms(arm, 0.15)
        + arm.transforms(dict(zip(JOINT_NAMES, Q_E0)))
        + [marker_estimate_transform(c_T_m)]
    )
    w_T_m = compose(tfs, FRAME_WORLD, "marker_estimate")
    assert np.allclose(w_T_m.homogeneous, (ArmKinematics().w_T_c(Q_E0) * c_T_m).homogeneous, atol=1e-9)


def test_mobile_tree_wheels_and_odom():
    tree = UrdfTree(MOBILE_URDF)
    assert tree.root_link == "mobile_base"
    w_T_r0 = pin.SE3(pin.rpy.rpyToMatrix(0, 0, 0.5), np.array([1.5, 0.2, 0.0]))
    odom_T_r = pin.SE3(pin.rpy.rpyToMatrix(0, 0, -0.3), np.array([0.4, 0.1, 0.0]))
    tfs = (
        mobile_static_transforms(tree, w_T_r0)
        + [odom_transform(odom_T_r)]
        + tree.transforms({"wheel_left_joint": 1.0, "wheel_right_joint": -2.0})
    )
    assert np.allclose(compose(tfs, FRAME_WORLD, "mobile_base").homogeneous, (w_T_r0 * odom_T_r).homogeneous)
    # a wheel turned by a about its axis: the wheel's pose relative to its zero pose is a rotation by a
    zero = {t.child: t.T for t in tree.transforms({"wheel_left_joint": 0.0, "wheel_right_joint": 0.0})}
    turned = {t.child: t.T for t in tfs if t.child.startswith("wheel")}
    rel = zero["wheel_left"].inverse() * turned["wheel_left"]
    assert np.isclose(np.linalg.norm(pin.log3(rel.rotation)), 1.0)
    assert np.allclose(rel.translation, 0)
    with pytest.raises(ValueError, match="wheel_right_joint"):
        tree.transforms({"wheel_left_joint": 0.0})


def test_tf2_msgs_type_hash_is_the_standard_one():
    """The type hash rosidl generated during set-up equals the one rosbags computes from its own (Jazzy)
    definitions of tf2_msgs/msg/TFMessage, i.e. the type RViz and Foxglove know."""
    from rosbags.typesys import Stores, get_typestore

    share = Path(sys.prefix) / "share" / "tf2_msgs" / "msg" / "TFMessage.json"
    generated = json.loads(share.read_text())["type_hashes"][0]
    assert generated["type_name"] == "tf2_msgs/msg/TFMessage"
    ts = get_typestore(Stores.ROS2_JAZZY)
    assert generated["hash_string"] == ts.hash_rihs01("tf2_msgs/msg/TFMessage")
    from tf2_msgs.msg import TFMessage  # noqa: F401  (the Python type is importable from the venv)
