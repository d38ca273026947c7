"""vs_interfaces: conversions validate their input and name the offending field."""

import math

import numpy as np
import pinocchio as pin
import pytest
from geometry_msgs.msg import Pose
from sensor_msgs.msg import Image, JointState

from vs_interfaces import conversions as cv
from vs_interfaces import se3
from vs_interfaces.camera import Pinhole, StereoRig
from vs_interfaces.contract import JOINT_NAMES, MARKER_BALLS, TOPIC_TYPES, TOPICS, W_T_E0
from vs_interfaces.paper import E1_START_C_PSI_M


def test_psi_roundtrip_and_eta_positive():
    rng = np.random.default_rng(1)
    for _ in range(100):
        eps = rng.normal(size=3)
        eps *= rng.uniform(0, 0.99) / np.linalg.norm(eps)
        psi = np.concatenate([rng.uniform(-1, 1, 3), eps])
        T = se3.psi_to_se3(psi)
        np.testing.assert_allclose(se3.se3_to_psi(T), psi, atol=1e-12)
        np.testing.assert_allclose(T.rotation @ T.rotation.T, np.eye(3), atol=1e-12)


def test_paper_example_one_degree_about_x():
    # SPEC Sec. 2: 1 degree about x is eps1 = sin(0.5 deg) = 0.0087
    T = pin.SE3(pin.utils.rotate("x", math.radians(1.0)), np.zeros(3))
    assert se3.se3_to_psi(T)[3] == pytest.approx(math.sin(math.radians(0.5)), abs=1e-12)


def test_psi_outside_unit_ball_and_nan_rejected():
    with pytest.raises(ValueError, match=r"\|ε\|"):
        se3.psi_to_se3([0, 0, 1, 0.8, 0.8, 0])
    with pytest.raises(ValueError, match="not finite"):
        se3.psi_to_se3([0, float("nan"), 1, 0, 0, 0])


def test_pose_roundtrip():
    T = se3.psi_to_se3(E1_START_C_PSI_M)
    back = cv.pose_to_se3(cv.se3_to_pose(T))
    assert back.isApprox(T, 1e-12)


@pytest.mark.parametrize(
    "field,value,match",
    [
        ("position.x", float("nan"), "Pose.position is not finite"),
        ("orientation.w", float("inf"), "Pose.orientation is not finite"),
        ("orientation.w", 3.0, "Pose.orientation is not a unit quaternion"),
    ],
)
def test_pose_bad_input_names_field(field, value, match):
    msg = Pose()
    obj, attr = field.split(".")
    setattr(getattr(msg, obj), attr, value)
    with pytest.raises(ValueError, match=match):
        cv.pose_to_se3(msg)


def _image(w=4, h=3, enc="rgb8", step=None, data=None):
    m = Image()
    m.width, m.height, m.encoding = w, h, enc
    m.step = w * 3 if step is None else step
    m.data = bytes(range(m.step * h % 256)) * 0 + bytes(m.step * h) if data is None else data
    return m


def test_image_roundtrip_rgb_and_bgr():
    rng = np.random.default_rng(0)
    a = rng.integers(0, 255, (5, 7, 3), dtype=np.uint8)
    msg = cv.ndarray_to_image(a, cv.ns_to_stamp(5), "cam")
    np.testing.assert_array_equal(cv.image_to_ndarray(msg), a)
    bgr = cv.ndarray_to_image(a[:, :, ::-1].copy(), cv.ns_to_stamp(5), "cam", encoding="bgr8")
    np.testing.assert_array_equal(cv.image_to_ndarray(bgr), a)


def test_image_with_row_padding():
    a = np.arange(2 * 3 * 3, dtype=np.uint8).reshape(2, 3, 3)
    padded = np.zeros((2, 12), np.uint8)
    padded[:, :9] = a.reshape(2, 9)
    msg = _image(3, 2, step=12, data=padded.tobytes())
    np.testing.assert_array_equal(cv.image_to_ndarray(msg), a)


@pytest.mark.parametrize(
    "kw,match",
    [
        ({"enc": "mono8"}, "Image.encoding 'mono8' is not supported"),
        ({"enc": "16UC1"}, "Image.encoding"),
        ({"data": bytes(10)}, "Image.data has 10 bytes, but step\\*height = 36"),
        ({"step": 5}, "Image.step 5 is smaller than width\\*channels = 12"),
        ({"w": 0}, "Image.width/height must be positive"),
    ],
)
def test_image_bad_input_names_field(kw, match):
    with pytest.raises(ValueError, match=match):
        cv.image_to_ndarray(_image(**kw))


def test_joint_state_reorders_and_validates():
    msg = JointState()
    msg.name = list(reversed(JOINT_NAMES))
    msg.position = [float(i) for i in range(7)]
    msg.velocity = [0.0] * 7
    out = cv.joint_state_to_arrays(msg)
    np.testing.assert_array_equal(out["position"], np.arange(7)[::-1])
    msg.velocity = [0.0] * 6
    with pytest.raises(ValueError, match="JointState.velocity has 6 values for 7 names"):
        cv.joint_state_to_arrays(msg)
    msg.velocity = [float("nan")] * 7
    with pytest.raises(ValueError, match="JointState.velocity is not finite"):
        cv.joint_state_to_arrays(msg)
    msg.name = ["a"] * 7
    with pytest.raises(ValueError, match="duplicates"):
        cv.joint_state_to_arrays(msg)
    msg.name = JOINT_NAMES[:6] + ("X",)
    with pytest.raises(ValueError, match=r"lacks joints \['W2'\]"):
        cv.joint_state_to_arrays(msg)


def test_stereo_camera_info_roundtrip():
    rig = StereoRig(Pinhole.from_hfov(320, 240, 38.0), 0.15)
    left, right = cv.stereo_camera_infos(rig, cv.ns_to_stamp(0), "l", "r")
    assert right.p[3] == pytest.approx(-rig.camera.fx * 0.15)
    back = cv.camera_infos_to_rig(left, right)
    assert back.baseline == pytest.approx(0.15)
    assert back.camera.fx == pytest.approx(0.5 * 320 / math.tan(math.radians(19.0)))
    right.width = 640
    with pytest.raises(ValueError, match="sizes differ"):
        cv.camera_infos_to_rig(left, right)


def test_stereo_projection_disparity():
    rig = StereoRig(Pinhole.from_hfov(320, 240, 38.0), 0.15)
    pl, pr = rig.project(np.array([0.0, 0.0, 1.0]))
    # a point on the axis at 1 m: disparity = fx * b / z, centred between the two images
    assert pl[0] - pr[0] == pytest.approx(rig.camera.fx * 0.15)
    assert rig.depth_per_pixel_disparity(1.0) == pytest.approx(1.0 / (rig.camera.fx * 0.15))


def test_contract_consistency():
    assert len(JOINT_NAMES) == 7
    assert set(TOPIC_TYPES) == set(vars(TOPICS).values())
    # Eq. (15): the optical axis of Σ_E0 is +x_W
    np.testing.assert_array_equal(W_T_E0[:3, 2], [1, 0, 0])
    pts = np.array(list(MARKER_BALLS.values()))
    assert np.linalg.matrix_rank(pts - pts.mean(axis=0)) == 2  # three non-collinear points
    np.testing.assert_allclose(np.linalg.norm(pts, axis=1), 0.15)


def test_stamp_conversions():
    assert cv.stamp_to_ns(cv.ns_to_stamp(1_234_567_890_123)) == 1_234_567_890_123
    with pytest.raises(ValueError):
        cv.ns_to_stamp(-1)
