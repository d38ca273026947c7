"""An "instant responder" for tests and benchmarks: answers every frame of vs-sim at once.

It plays the recogniser + servo pair in the smallest possible way: for each frame joint state
(``TOPICS.frame_joint_states``, stamped t_k) it publishes a joint-velocity command stamped t_k with
q̇_d = ``velocity(k, t_k, q)``, which closes vs-sim's lockstep loop with no processing time. It attaches to
any rclpy node (e.g. the test harness's ``ros_graph.node``); it is test tooling, not a suite node.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from sensor_msgs.msg import JointState

from vs_interfaces.contract import CAMERA_FPS, JOINT_NAMES, TOPICS, qos
from vs_interfaces.conversions import joint_state_to_arrays, stamp_to_ns

VelocityFn = Callable[[int, int, np.ndarray], "np.ndarray | list[float] | None"]


class InstantResponder:
    """``velocity(k, stamp_ns, q)`` -> q̇_d for frame k (None: do not answer this frame). ``names`` = None
    sends unnamed commands; a list sends those names (e.g. to test the sim's checks)."""

    def __init__(
        self,
        node,
        velocity: VelocityFn,
        *,
        fps: float = CAMERA_FPS,
        names=JOINT_NAMES,
        answer_each_frame_once: bool = True,
    ):
        self.node, self.velocity, self.fps = node, velocity, fps
        self.names = None if names is None else list(names)
        self.once = answer_each_frame_once
        self.frames: dict[int, JointState] = {}  # stamp ns -> the frame joint state
        self.answered: dict[int, list[float]] = {}  # stamp ns -> q̇_d sent
        self.pub = node.create_publisher(JointState, TOPICS.joint_command, qos("command"))
        self.sub = node.create_subscription(JointState, TOPICS.frame_joint_states, self._on_frame, qos("sensor"))

    def frame_index(self, stamp_ns: int) -> int:
        return int(round(stamp_ns * 1e-9 * self.fps))

    def _on_frame(self, msg: JointState) -> None:
        ns = stamp_to_ns(msg.header.stamp)
        self.frames[ns] = msg
        if self.once and ns in self.answered:
            return
        q = joint_state_to_arrays(msg, fields=("position",))["position"]
        v = self.velocity(self.frame_index(ns), ns, q)
        if v is None:
            return
        cmd = JointState()
        cmd.header.stamp = msg.header.stamp
        if self.names is not None:
            cmd.name = self.names
        cmd.velocity = [float(x) for x in v]
        self.answered[ns] = list(cmd.velocity)
        self.pub.publish(cmd)

    def trajectory(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(stamps ns, q, q̇) of the frames seen so far, in time order."""
        stamps = sorted(self.frames)
        arr = [joint_state_to_arrays(self.frames[s], fields=("position", "velocity")) for s in stamps]
        return (
            np.array(stamps),
            np.array([a["position"] for a in arr]).reshape(-1, 7),
            np.array([a["velocity"] for a in arr]).reshape(-1, 7),
        )

    def close(self) -> None:
        self.node.destroy_subscription(self.sub)
        self.node.destroy_publisher(self.pub)
