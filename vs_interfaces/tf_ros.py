"""The ROS side of TF and robot models: publishers of /tf, /tf_static and a robot_description (rclpy).

``RobotTfPublisher`` is what robot_state_publisher does for one URDF, inside the node that owns the robot:
the URDF text on a latched std_msgs/String, the fixed joints (plus any extra static transforms) once on the
latched /tf_static, and the moving joints on /tf for each joint-state sample it is given. The transforms
come from the pure ``vs_interfaces.tf_tree``.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping

from builtin_interfaces.msg import Time
from std_msgs.msg import String
from tf2_msgs.msg import TFMessage

from .contract import TOPICS, qos
from .conversions import tf_message, tf_message_bytes
from .tf_tree import Transform, UrdfTree


class TfPublisher:
    """/tf and /tf_static publishers of one node (tf2's TransformBroadcaster + StaticTransformBroadcaster)."""

    def __init__(self, node):
        self._pub = node.create_publisher(TFMessage, TOPICS.tf, qos("tf"))
        self._pub_static = node.create_publisher(TFMessage, TOPICS.tf_static, qos("latched"))
        self._static: list[Transform] = []

    @property
    def publisher(self):
        """The /tf publisher (e.g. to wait until it matched its subscribers)."""
        return self._pub

    def send(self, transforms: Iterable[Transform], stamp: Time) -> None:
        self._pub.publish(tf_message_bytes(transforms, stamp))  # the message's bytes, written directly

    def send_static(self, transforms: Iterable[Transform], stamp: Time) -> None:
        """Add static transforms; the latched message always holds all of this node's (as tf2 does)."""
        children = {t.child for t in transforms}
        self._static = [t for t in self._static if t.child not in children] + list(transforms)
        self._pub_static.publish(tf_message(self._static, stamp))


class RobotTfPublisher(TfPublisher):
    """robot_state_publisher for one URDF: its description, its fixed joints, its moving joints."""

    def __init__(
        self,
        node,
        tree: UrdfTree,
        description_topic: str,
        static: Iterable[Transform] | None = None,
        stamp: Time | None = None,
    ):
        super().__init__(node)
        self.tree = tree
        self._pub_desc = node.create_publisher(String, description_topic, qos("latched"))
        self._pub_desc.publish(String(data=tree.urdf_text))
        self.send_static(tree.static_transforms() if static is None else list(static), stamp or Time())

    def send_joints(self, positions: Mapping[str, float], stamp: Time, extra: Iterable[Transform] = ()) -> None:
        self.send(self.tree.transforms(positions) + list(extra), stamp)


def frustum_markers(rig, frames: tuple[str, str], depth: float, stamp: Time):
    """visualization_msgs/MarkerArray: each camera's viewing pyramid to ``depth`` [m] as a LINE_LIST in its optical
    frame (frame_locked: it moves with the frame on /tf)."""
    from geometry_msgs.msg import Point
    from visualization_msgs.msg import Marker, MarkerArray

    from .tf_tree import frustum_lines

    c = rig.camera
    out = MarkerArray()
    for i, frame in enumerate(frames):
        m = Marker()
        m.header.stamp, m.header.frame_id = stamp, frame
        m.ns, m.id, m.type, m.action, m.frame_locked = "camera_frustum", i, Marker.LINE_LIST, Marker.ADD, True
        m.pose.orientation.w = 1.0
        m.scale.x = 0.003
        m.color.r, m.color.g, m.color.b, m.color.a = (0.2, 0.6, 1.0, 0.8) if i == 0 else (1.0, 0.5, 0.2, 0.8)
        m.points = [
            Point(x=float(p[0]), y=float(p[1]), z=float(p[2]))
            for p in frustum_lines(c.width, c.height, c.fx, c.fy, c.cx, c.cy, depth)
        ]
        out.markers.append(m)
    return out
