"""What the graph tests that drive one node by hand share (tests/graph/test_nodes_alone.py,
test_reliability_bad_input.py): the input messages a neighbour would send, the recogniser's five input
publishers, and the node's own /diagnostics (health and its ``bad_input.<kind>`` counters)."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseStamped
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import CameraInfo, Image, JointState

from vs_interfaces import se3
from vs_interfaces.contract import FRAME_CAMERA, FRAME_CAMERA_LEFT, FRAME_CAMERA_RIGHT, TOPICS
from vs_interfaces.conversions import (
    arrays_to_joint_state,
    ndarray_to_image,
    ns_to_stamp,
    se3_to_pose,
    stereo_camera_infos,
)
from vs_interfaces.kinematics import Q_E0
from vs_interfaces.msg import PoseEstimate
from vs_interfaces.paper import E1_START_C_PSI_M

STARTUP = 120.0  # s: generous, the machine is shared
ERROR = 2  # diagnostic_msgs/DiagnosticStatus.ERROR
E1_START = list(E1_START_C_PSI_M)


def joint_state(ns: int, **over: Any) -> JointState:
    """The arm at Q_E0, at rest, stamped ``ns``; ``over`` replaces message fields."""
    m = arrays_to_joint_state(ns_to_stamp(ns), position=Q_E0, velocity=np.zeros(7), effort=np.zeros(7))
    for k, v in over.items():
        setattr(m, k, v)
    return m


def stamped_pose(
    msg: Any,
    ns: int,
    psi: Any,
    frame_id: str,
    pos: Any = None,
    quat: Any = None,
    sec: int | None = None,
    nanosec: int | None = None,
) -> Any:
    """Fill ``msg`` (anything with header + pose): stamp ``ns`` (or its fields ``sec`` / ``nanosec``), pose ψ,
    then the raw ``pos`` / ``quat`` overrides (to build malformed poses the conversions would refuse)."""
    msg.header.stamp = ns_to_stamp(max(ns, 0))
    if sec is not None:
        msg.header.stamp.sec = sec
    if nanosec is not None:
        msg.header.stamp.nanosec = nanosec
    msg.header.frame_id = frame_id
    msg.pose = se3_to_pose(se3.psi_to_se3(psi))
    if pos is not None:
        msg.pose.position.x, msg.pose.position.y, msg.pose.position.z = pos
    if quat is not None:
        o = msg.pose.orientation
        o.x, o.y, o.z, o.w = quat
    return msg


def estimate(ns: int, psi: Any = None, frame_id: str = FRAME_CAMERA, fitness: float = 0.9, **kw: Any) -> PoseEstimate:
    """A valid GA estimate of ᶜT_M = ψ (E1's start) stamped ``ns``; ``kw`` as :func:`stamped_pose`."""
    m = stamped_pose(PoseEstimate(), ns, E1_START if psi is None else psi, frame_id, **kw)
    m.fitness, m.valid, m.estimator = fitness, True, "ga"
    return m


def goal(ns: int, psi: Any, frame_id: str = FRAME_CAMERA, **kw: Any) -> PoseStamped:
    return stamped_pose(PoseStamped(), ns, psi, frame_id, **kw)


def clock(sec: int, nanosec: int = 0) -> Clock:
    c = Clock()
    c.clock.sec, c.clock.nanosec = sec, nanosec
    return c


def render_e1_start():
    """(rig, (left, right)): the marker at E1's start rendered by vs_sim's renderer."""
    from vs_sim.scene import MarkerScene

    with MarkerScene() as scene:
        return scene.rig, scene.render(se3.psi_to_se3(E1_START))


class RecognitionInputs:
    """The five topics vs-recognition subscribes to (images, camera infos, frame joint states) plus /clock,
    published by the test's node."""

    TOPICS = (
        ("left", Image, TOPICS.left_image),
        ("right", Image, TOPICS.right_image),
        ("info_l", CameraInfo, TOPICS.left_info),
        ("info_r", CameraInfo, TOPICS.right_info),
        ("js", JointState, TOPICS.frame_joint_states),
    )

    def __init__(self, g: Any, rig: Any, left: np.ndarray, right: np.ndarray):
        self.g, self.rig, self.left, self.right = g, rig, left, right
        self.pubs = {k: g.publisher(topic, t, "sensor") for k, t, topic in self.TOPICS}
        self.pub_clock = g.publisher(TOPICS.clock, Clock, "clock")

    def wait_subscribed(self, extra: Callable[[], bool] = lambda: True) -> None:
        self.g.spin_until(
            lambda: all(p.get_subscription_count() > 0 for p in self.pubs.values()) and extra(),
            STARTUP,
            what="vs-recognition's subscriptions",
        )
        self.g.spin_for(1.0)

    def images(self, t: int) -> tuple[Image, Image]:
        return (
            ndarray_to_image(self.left, ns_to_stamp(t), FRAME_CAMERA_LEFT),
            ndarray_to_image(self.right, ns_to_stamp(t), FRAME_CAMERA_RIGHT),
        )

    def infos(self, t: int, mutate: Callable[[CameraInfo, CameraInfo], Any] | None = None) -> None:
        left, right = stereo_camera_infos(self.rig, ns_to_stamp(t), FRAME_CAMERA_LEFT, FRAME_CAMERA_RIGHT)
        if mutate is not None:
            left, right = mutate(left, right)
        self.pubs["info_l"].publish(left)
        self.pubs["info_r"].publish(right)

    def frame(
        self, t: int, l_img: Image | None = None, r_img: Image | None = None, js: JointState | None = None
    ) -> None:
        """/clock t, the frame joint state, then the pair (each replaceable)."""
        self.pub_clock.publish(clock(t // 1_000_000_000, t % 1_000_000_000))
        self.pubs["js"].publish(js if js is not None else joint_state(t))
        self.g.spin_for(0.03)
        li, ri = self.images(t)
        self.pubs["left"].publish(l_img if l_img is not None else li)
        self.pubs["right"].publish(r_img if r_img is not None else ri)
        self.g.spin_for(0.03)


def diagnostics(g: Any, node_name: str, timeout: float = 30.0) -> tuple[Any, dict[str, str]]:
    """The node's next /diagnostics status and its values."""
    msg = g.wait_for(TOPICS.diagnostics, DiagnosticArray, lambda m: any(s.name == node_name for s in m.status), timeout)
    st = next(s for s in msg.status if s.name == node_name)
    return st, {kv.key: kv.value for kv in st.values}


def healthy(g: Any, node_name: str, timeout: float = 30.0) -> dict[str, str]:
    """The node's own /diagnostics status: reported, not ERROR, no callback failure."""
    st, values = diagnostics(g, node_name, timeout)
    assert st.level[0] != ERROR and values["callback_failures"] == "0", (st.message, values)
    return values


def assert_counted(g: Any, node_name: str, sent: Mapping[str, int], timeout: float = 30.0) -> dict[str, int]:
    """Until the node's /diagnostics counts at least ``sent[kind]`` rejections of every kind (its
    ``bad_input.<kind>`` counters); a clear failure naming the kinds it under-counts."""
    got: dict[str, int] = {}

    def counted() -> bool:
        st = g.health.get(node_name)
        if st is None:
            return False
        values = {kv.key: kv.value for kv in st.values}
        got.clear()
        got.update({k: int(values.get(f"bad_input.{k}", 0)) for k in sent})
        return all(got[k] >= n for k, n in sent.items())

    try:
        g.spin_until(counted, timeout, what=f"{node_name}'s /diagnostics counting every bad input")
    except AssertionError as exc:
        short = {k: (got.get(k), n) for k, n in sent.items() if got.get(k, 0) < n}
        raise AssertionError(f"{node_name} counted fewer rejections than sent (counted, sent): {short}") from exc
    return got
