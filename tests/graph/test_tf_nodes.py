"""vs-mobile-target publishes its TF like a robot's base driver + robot_state_publisher: odom -> mobile_base from
its wheel odometry (equal to /mobile_target/odom), the wheels on /tf, world -> odom and the fixed links on the
latched /tf_static, its URDF on /mobile_target/robot_description (latched: a late subscriber still gets them)."""

from pathlib import Path

import numpy as np
import pytest
from nav_msgs.msg import Odometry
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from std_msgs.msg import String
from tf2_msgs.msg import TFMessage

from vs_interfaces.contract import FRAME_MOBILE_BASE, FRAME_ODOM, FRAME_WORLD, TOPICS, qos
from vs_interfaces.conversions import ns_to_stamp, pose_to_se3, stamp_to_ns, transform_to_se3
from vs_interfaces.robot import MOBILE_ROBOT_URDF

pytestmark = pytest.mark.graph

LATCHED = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)


def test_mobile_target_tf_and_description(ros_graph):
    g = ros_graph
    g.start_node(
        "vs-mobile-target",
        {"profile": "circle", "start_delay": 0.0, "initial_x": 1.5, "initial_y": 0.2, "initial_yaw_deg": 30.0},
    )
    tf, odom = {}, {}
    g.node.create_subscription(
        TFMessage,
        TOPICS.tf,
        lambda m: [
            tf.setdefault(stamp_to_ns(t.header.stamp), {}).__setitem__(t.child_frame_id, t) for t in m.transforms
        ],
        qos("tf"),
    )
    g.node.create_subscription(
        Odometry, TOPICS.mobile_odom, lambda m: odom.__setitem__(stamp_to_ns(m.header.stamp), m), qos("state")
    )
    pub = g.publisher(TOPICS.clock, Clock, qos("clock"))
    g.spin_until(lambda: pub.get_subscription_count() >= 1, timeout=90, what="vs-mobile-target to match /clock")
    g.spin_for(1.0)
    stamps = [int(k * 0.1e9) for k in range(1, 21)]  # 2 s of sim time, 10 Hz clock
    for t in stamps:
        msg = Clock()
        msg.clock = ns_to_stamp(t)
        pub.publish(msg)
        g.spin_until(lambda t=t: t in tf and t in odom, timeout=30, what=f"/tf and odom stamped {t} ns")
    for t in stamps:
        ts = tf[t][FRAME_MOBILE_BASE]
        assert ts.header.frame_id == FRAME_ODOM
        assert np.allclose(transform_to_se3(ts).homogeneous, pose_to_se3(odom[t].pose.pose).homogeneous, atol=1e-9)
        assert {"wheel_left", "wheel_right"} <= set(tf[t])
    moved = np.linalg.norm(transform_to_se3(tf[stamps[-1]][FRAME_MOBILE_BASE]).translation)
    assert moved > 0.01  # the circle profile drove the robot
    # latched: subscribed only now, after they were published
    static = g.wait_for(TOPICS.tf_static, TFMessage, qos=LATCHED, timeout=30)
    by_child = {t.child_frame_id: t for t in static.transforms}
    assert by_child[FRAME_ODOM].header.frame_id == FRAME_WORLD
    w_T_odom = transform_to_se3(by_child[FRAME_ODOM])
    assert np.allclose(w_T_odom.translation, [1.5, 0.2, 0.0], atol=1e-9)
    assert np.isclose(np.degrees(np.arctan2(w_T_odom.rotation[1, 0], w_T_odom.rotation[0, 0])), 30.0)
    assert {"caster", "marker_mount"} <= set(by_child)
    desc = g.wait_for(TOPICS.mobile_robot_description, String, qos=LATCHED, timeout=30)
    assert desc.data == Path(MOBILE_ROBOT_URDF).read_text()
