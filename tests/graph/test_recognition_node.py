"""vs-recognition as a real process, fed by the test over DDS with images rendered by vs_sim's camera code:
each kind of bad input (missing camera info, wrong encoding, unpaired / out-of-order images, a frame
joint state too old for MFF, a malformed joint state) is logged, the pair or MFF is skipped, the
population is kept and the node keeps serving; bad parameters refuse to start (exit code 2)."""

from __future__ import annotations

import time

import numpy as np
import pytest
from sensor_msgs.msg import CameraInfo, Image, JointState

from vs_interfaces.contract import FRAME_CAMERA, FRAME_CAMERA_LEFT, FRAME_CAMERA_RIGHT, JOINT_NAMES, TOPICS
from vs_interfaces.conversions import (
    arrays_to_joint_state,
    ndarray_to_image,
    ns_to_stamp,
    stamp_to_ns,
    stereo_camera_infos,
)
from vs_interfaces.kinematics import Q_E0
from vs_interfaces.msg import PoseEstimate
from vs_interfaces.paper import E1_START_C_PSI_M
from vs_interfaces.se3 import psi_to_se3
from vs_sim.scene import MarkerScene

pytestmark = pytest.mark.graph

F = 33_333_333  # one frame [ns]
E1_START = list(E1_START_C_PSI_M)
STARTUP = 90.0  # s: generous, the machine is shared


@pytest.fixture(scope="module")
def images():
    with MarkerScene() as scene:
        return scene.rig, scene.render(psi_to_se3(E1_START))


class Feeder:
    """Publishes what vs-sim would (images, camera infos, frame joint states) and collects the estimates."""

    def __init__(self, g, rig, pair):
        self.g, self.rig, (self.left, self.right) = g, rig, pair
        n = g.node
        self.pub = {
            k: n.create_publisher(t, topic, 10)
            for k, t, topic in (
                ("left", Image, TOPICS.left_image),
                ("right", Image, TOPICS.right_image),
                ("info_l", CameraInfo, TOPICS.left_info),
                ("info_r", CameraInfo, TOPICS.right_info),
                ("js", JointState, TOPICS.frame_joint_states),
            )
        }
        self.estimates: dict[int, PoseEstimate] = {}
        self.sub = n.create_subscription(
            PoseEstimate, TOPICS.pose_estimate, lambda m: self.estimates.setdefault(stamp_to_ns(m.header.stamp), m), 20
        )

    def wait_connected(self, node_name="rec"):
        self.g.spin_until(
            lambda: (
                all(p.get_subscription_count() > 0 for p in self.pub.values()) and self.sub.get_publisher_count() > 0
            ),
            STARTUP,
            what=f"{node_name}'s topics",
        )
        self.g.spin_for(1.0)  # matching is not symmetric at once: give the node's side time to match too

    def infos(self, t):
        l, r = stereo_camera_infos(self.rig, ns_to_stamp(t), FRAME_CAMERA_LEFT, FRAME_CAMERA_RIGHT)
        self.pub["info_l"].publish(l)
        self.pub["info_r"].publish(r)

    def image(self, side, t, encoding="rgb8"):
        img = ndarray_to_image(
            self.left if side == "left" else self.right,
            ns_to_stamp(t),
            FRAME_CAMERA_LEFT if side == "left" else FRAME_CAMERA_RIGHT,
        )
        if encoding != "rgb8":
            img.encoding = encoding
        self.pub[side].publish(img)

    def joint_state(self, t, q=Q_E0, q_dot=np.zeros(7)):
        self.pub["js"].publish(arrays_to_joint_state(ns_to_stamp(t), position=q, velocity=q_dot))

    def frame(self, t, *, infos=True, js=True, encoding="rgb8"):
        if js:
            self.joint_state(t)
        if infos:
            self.infos(t)
        self.g.spin_for(0.1)
        self.image("left", t, encoding)
        self.image("right", t, encoding)

    def estimate(self, t, timeout=30.0) -> PoseEstimate:
        self.g.spin_until(lambda: t in self.estimates, timeout, what=f"the estimate stamped {t} ns")
        return self.estimates[t]

    def none_for(self, t, seconds=1.5):
        self.g.spin_for(seconds)
        assert t not in self.estimates, f"an estimate for the bad pair stamped {t} ns was published"


def log(g, name="rec"):
    return g.nodes[name].log_path.read_text()


def start(g, images, **params):
    g.start_node("vs-recognition", params=params or None, name="rec")
    f = Feeder(g, *images)
    f.wait_connected()
    return f


def test_missing_camera_info_skips_the_pair_and_the_next_one_is_served(ros_graph, images):
    f = start(ros_graph, images)
    f.frame(1 * F, infos=False)
    f.none_for(1 * F)
    assert "CameraInfo" in log(ros_graph)
    f.frame(2 * F)
    est = f.estimate(2 * F)
    assert est.generation == 0 and est.header.frame_id == FRAME_CAMERA and est.estimator == "ga"
    assert ros_graph.nodes["rec"].alive()


def test_a_distortion_model_it_cannot_use_is_refused_in_one_line(ros_graph, images):
    """A CameraInfo with a lens model the recogniser cannot project (not plumb_bob): the pair is skipped with one
    line naming the model; with a usable CameraInfo again the next pair is served."""
    f = start(ros_graph, images)
    l, r = stereo_camera_infos(f.rig, ns_to_stamp(1 * F), FRAME_CAMERA_LEFT, FRAME_CAMERA_RIGHT)
    for m in (l, r):
        m.distortion_model = "equidistant"
        m.d = [0.1, 0.0, 0.0, 0.0]
    f.pub["info_l"].publish(l)
    f.pub["info_r"].publish(r)
    f.frame(1 * F, infos=False)
    f.none_for(1 * F)
    lines = [x for x in log(ros_graph).splitlines() if "[camera_info]" in x]
    assert len(lines) == 1 and "'equidistant'" in lines[0] and "plumb_bob" in lines[0]
    f.frame(2 * F)
    assert f.estimate(2 * F).generation == 0
    assert ros_graph.nodes["rec"].alive()


def test_wrong_encoding_skips_the_pair_and_keeps_the_population(ros_graph, images):
    f = start(ros_graph, images)
    f.frame(1 * F)
    assert f.estimate(1 * F).generation == 0
    f.frame(2 * F, encoding="mono8")
    f.none_for(2 * F)
    assert "Image.encoding 'mono8' is not supported" in log(ros_graph)
    f.frame(3 * F)
    assert f.estimate(3 * F).generation == 1  # the bad pair consumed no generation
    f.frame(4 * F, encoding="bgr8")  # bgr8 is converted, not rejected
    assert f.estimate(4 * F).generation == 2


def test_unpaired_and_out_of_order_images_are_dropped(ros_graph, images):
    f = start(ros_graph, images)
    f.infos(0)
    f.image("left", 1 * F)  # its right image never comes
    f.g.spin_for(0.3)
    f.frame(2 * F)
    assert f.estimate(2 * F).generation == 0
    assert "[unpaired] left image stamped 33333333 ns" in log(ros_graph)
    f.frame(1 * F)  # older than the pair just served
    f.none_for(1 * F)
    assert "[out_of_order]" in log(ros_graph)
    f.frame(3 * F)
    assert f.estimate(3 * F).generation == 1


def test_a_joint_state_too_old_for_mff_skips_mff_for_that_pair_only(ros_graph, images):
    f = start(ros_graph, images)
    f.frame(1 * F, js=False)
    f.joint_state(1 * F - 5_000_000)  # stamped 5 ms before the frame: not the frame's joint state
    first = f.estimate(1 * F)
    assert not first.mff_applied  # the first pair has no interval to feed forward
    f.frame(2 * F)
    est = f.estimate(2 * F)
    assert not est.mff_applied and est.generation == 1
    text = log(ros_graph)
    assert "[mff_skipped]" in text and "no frame joint state stamped at the previous pair" in text
    f.frame(3 * F)  # the joint state stamped 2F came with frame 2: MFF works again
    assert f.estimate(3 * F).mff_applied


def test_a_malformed_joint_state_is_rejected_and_the_node_keeps_serving(ros_graph, images):
    f = start(ros_graph, images)
    bad = arrays_to_joint_state(ns_to_stamp(1 * F), position=Q_E0, velocity=np.zeros(7))
    bad.velocity = [float("nan")] * 7
    f.pub["js"].publish(bad)
    short = JointState(name=list(JOINT_NAMES[:3]), position=[0.0] * 3, velocity=[0.0] * 3)
    short.header.stamp = ns_to_stamp(1 * F)
    f.pub["js"].publish(short)
    f.g.spin_for(0.3)
    f.frame(1 * F, js=False)
    assert f.estimate(1 * F).generation == 0
    text = log(ros_graph)
    assert "[joint_state] JointState.velocity is not finite" in text  # one throttled line for the kind
    f.frame(2 * F)  # no valid joint state at 1F: MFF skipped, estimate served
    assert not f.estimate(2 * F).mff_applied


def test_a_re_sent_pair_gets_the_same_answer_without_another_generation(ros_graph, images):
    f = start(ros_graph, images)
    f.frame(1 * F)
    first = f.estimate(1 * F)
    got = []
    sub = ros_graph.node.create_subscription(PoseEstimate, TOPICS.pose_estimate, got.append, 20)
    f.frame(1 * F)  # vs-sim re-sends frame 0 until it is answered
    ros_graph.spin_until(lambda: len(got) >= 1, 30, what="the answer to the re-sent pair")
    ros_graph.node.destroy_subscription(sub)
    assert got[0].generation == first.generation and got[0].pose == first.pose
    f.frame(2 * F)
    assert f.estimate(2 * F).generation == 1


def test_bad_parameters_refuse_to_start(ros_graph):
    """One case through the process (the table's checks are unit-tested in test_recognition_params)."""
    params, text = (
        {"box_min": [0.0, 0.0, 0.1, 0.0, 0.0, 0.0]},
        "refusing to start: parameter box_min[2] = 0.1 is outside",
    )
    bad = ros_graph.start_node("vs-recognition", params=params, name="bad")
    deadline = time.monotonic() + STARTUP
    while bad.alive() and time.monotonic() < deadline:
        time.sleep(0.1)
    assert bad.returncode == 2
    assert "refusing to start" in bad.log_path.read_text() and text in bad.log_path.read_text()
    ros_graph.nodes.pop("bad")  # its exit is the expected outcome, not a failure of the graph
