"""vs_interfaces.cdr: each writer's bytes deserialize, with rclpy, to exactly the message they stand for, and are
rclpy's own serialize_message bytes but where CDR pads (Fast-CDR leaves whatever its buffer held in the padding
between fields, and may append a few such bytes; the writer writes zeros and appends none); image_view reads a
serialized image back without copying."""

import numpy as np
import pytest

pytest.importorskip("rclpy")

from rclpy.serialization import deserialize_message, serialize_message  # noqa: E402

from vs_interfaces import cdr  # noqa: E402


def same(data: bytes, msg) -> bool:
    """``data`` serializes ``msg``: rclpy reads it back as ``msg``, and every byte that is not padding is rclpy's."""
    ref = serialize_message(msg)
    # (read back through rclpy on both sides: a float32 field of msg may hold a Python float's full precision)
    if deserialize_message(data, type(msg)) != deserialize_message(ref, type(msg)) or len(data) > len(ref):
        return False
    differ = np.flatnonzero(np.frombuffer(data, np.uint8) != np.frombuffer(ref[: len(data)], np.uint8))
    return all(data[i] == 0 for i in differ)  # where they differ, the writer wrote padding


RNG = np.random.default_rng(4)
STAMPS = [(0, 0), (12, 345_678_901), (2**31 - 1, 999_999_999)]
FRAMES = ["", "camera_left_optical", "w" * 37]


@pytest.mark.parametrize("sec, nanosec", STAMPS)
@pytest.mark.parametrize("frame_id", FRAMES)
@pytest.mark.parametrize("shape", [(240, 320, 3), (3, 5, 3), (1, 1, 3)])
def test_image(sec, nanosec, frame_id, shape):
    from sensor_msgs.msg import Image

    px = RNG.integers(0, 256, shape, dtype=np.uint8)
    m = Image(height=shape[0], width=shape[1], encoding="rgb8", is_bigendian=0, step=shape[1] * 3)
    m.header.stamp.sec, m.header.stamp.nanosec, m.header.frame_id = sec, nanosec, frame_id
    m.data = px.tobytes()
    data = cdr.image(sec, nanosec, frame_id, px)
    assert same(data, m)
    v = cdr.image_view(data)
    got = (v.header.stamp.sec, v.header.stamp.nanosec, v.header.frame_id, v.height, v.width, v.encoding, v.step)
    assert got == (sec, nanosec, frame_id, shape[0], shape[1], "rgb8", shape[1] * 3)
    assert np.array_equal(v.data.reshape(shape), px) and not v.data.flags.writeable
    assert np.shares_memory(v.data, np.frombuffer(data, np.uint8))
    from vs_interfaces.conversions import image_to_ndarray

    assert np.array_equal(image_to_ndarray(v), image_to_ndarray(deserialize_message(data, Image)))


def test_image_view_refuses_what_is_not_an_image():
    with pytest.raises(ValueError, match="sensor_msgs/Image"):
        cdr.image_view(b"\x00\x01\x00\x00\xff\xff")
    with pytest.raises(ValueError):
        cdr.image_view(b"nonsense")
    whole = cdr.image(1, 2, "cam", np.zeros((4, 4, 3), np.uint8))
    with pytest.raises(ValueError, match="announced"):
        cdr.image_view(whole[:-5])  # cut short


@pytest.mark.parametrize("sec, nanosec", STAMPS)
def test_pose_stamped_joint_state_clock(sec, nanosec):
    from geometry_msgs.msg import PoseStamped
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import JointState

    xyz, q = RNG.normal(size=3), RNG.normal(size=4)
    m = PoseStamped()
    m.header.stamp.sec, m.header.stamp.nanosec, m.header.frame_id = sec, nanosec, "world"
    m.pose.position.x, m.pose.position.y, m.pose.position.z = map(float, xyz)
    m.pose.orientation.x, m.pose.orientation.y, m.pose.orientation.z, m.pose.orientation.w = map(float, q)
    assert same(cdr.pose_stamped(sec, nanosec, "world", xyz, q), m)
    names = ["S1", "S2", "S3", "E1", "E2", "W1", "W2"]
    for fields in ({"position": 7, "velocity": 7, "effort": 7}, {"velocity": 7}, {}):
        arrays = {k: RNG.normal(size=n) for k, n in fields.items()}
        js = JointState(name=names if fields else [], **{k: v.tolist() for k, v in arrays.items()})
        js.header.stamp.sec, js.header.stamp.nanosec, js.header.frame_id = sec, nanosec, "base"
        assert same(cdr.joint_state(sec, nanosec, js.name, frame_id="base", **arrays), js)
    c = Clock()
    c.clock.sec, c.clock.nanosec = sec, nanosec
    assert same(cdr.clock(sec, nanosec), c)


def test_tf_message():
    from geometry_msgs.msg import TransformStamped
    from tf2_msgs.msg import TFMessage

    for n in (0, 1, 13):
        ts = []
        rows = []
        for i in range(n):
            xyzq = RNG.normal(size=7)
            t = TransformStamped()
            t.header.stamp.sec, t.header.stamp.nanosec, t.header.frame_id = 5, 6, f"parent_{i}" * (i % 3)
            t.child_frame_id = f"child{i}"
            tr, rot = t.transform.translation, t.transform.rotation
            tr.x, tr.y, tr.z = map(float, xyzq[:3])
            rot.x, rot.y, rot.z, rot.w = map(float, xyzq[3:])
            ts.append(t)
            rows.append((t.header.frame_id, t.child_frame_id, xyzq))
        assert same(cdr.tf_message(5, 6, rows), TFMessage(transforms=ts))


def test_marker_array():
    from geometry_msgs.msg import Point
    from std_msgs.msg import ColorRGBA
    from visualization_msgs.msg import Marker, MarkerArray

    specs = [
        ("model", Marker.SPHERE_LIST, Marker.ADD, 0.05, (1, 1, 1, 1), RNG.normal(size=(3, 3)), RNG.random((3, 4))),
        ("population", Marker.POINTS, Marker.ADD, 0.008, (1, 1, 1, 1), RNG.normal(size=(100, 3)), RNG.random((100, 4))),
        ("elite", Marker.SPHERE_LIST, Marker.ADD, 0.025, (1.0, 0.85, 0.0, 1.0), RNG.normal(size=(1, 3)), None),
        ("mff_prediction", Marker.SPHERE_LIST, Marker.DELETE, 0.0, (0, 0, 0, 0), None, None),
    ]
    out = cdr.Writer()
    out.u32(len(specs))
    ma = MarkerArray()
    for i, (ns, kind, action, scale, rgba, pts, cols) in enumerate(specs):
        cdr.marker(out, 7, 8, "camera", ns, i, kind, action, scale=scale, rgba=rgba, points=pts, colours=cols)
        m = Marker()
        m.header.stamp.sec, m.header.stamp.nanosec, m.header.frame_id = 7, 8, "camera"
        m.ns, m.id, m.type, m.action = ns, i, kind, action
        m.pose.orientation.w = 1.0
        m.scale.x = m.scale.y = m.scale.z = float(scale)
        m.color = ColorRGBA(r=float(rgba[0]), g=float(rgba[1]), b=float(rgba[2]), a=float(rgba[3]))
        if pts is not None:
            m.points = [Point(x=float(p[0]), y=float(p[1]), z=float(p[2])) for p in pts]
        if cols is not None:
            m.colors = [ColorRGBA(r=float(c[0]), g=float(c[1]), b=float(c[2]), a=float(c[3])) for c in cols]
        ma.markers.append(m)
    assert same(out.bytes(), ma)
    back = deserialize_message(out.bytes(), MarkerArray)
    assert [m.ns for m in back.markers] == [s[0] for s in specs] and len(back.markers[1].points) == 100


def test_conversions_bytes_are_their_messages():
    """conversions' *_bytes twins give the messages conversions builds (the same quaternion sign: w >= 0)."""
    import pinocchio as pin
    from geometry_msgs.msg import PoseStamped
    from tf2_msgs.msg import TFMessage

    from vs_interfaces.conversions import (
        ns_to_stamp,
        se3_to_pose_stamped,
        se3_to_pose_stamped_bytes,
        tf_message,
        tf_message_bytes,
    )
    from vs_interfaces.tf_tree import Transform

    stamp = ns_to_stamp(3_000_000_007)
    for _ in range(20):
        T = pin.SE3.Random()
        a = deserialize_message(se3_to_pose_stamped_bytes(T, stamp.sec, stamp.nanosec, "world"), PoseStamped)
        assert a == deserialize_message(serialize_message(se3_to_pose_stamped(T, stamp, "world")), PoseStamped)
    ts = [Transform(f"p{i}", f"c{i}", pin.SE3.Random()) for i in range(5)]
    a = deserialize_message(tf_message_bytes(ts, stamp), TFMessage)
    assert a == deserialize_message(serialize_message(tf_message(ts, stamp)), TFMessage)
    with pytest.raises(ValueError, match="not finite"):
        se3_to_pose_stamped_bytes(pin.SE3(np.eye(3), np.array([np.nan, 0.0, 0.0])), 0, 0, "w")


def test_servo_status_and_pose_estimate():
    from vs_interfaces.msg import PoseEstimate, ServoStatus

    for state, message in ((0, "tracking"), (3, ""), (4, "no joint state for this frame: é")):
        pe, oe, qd = RNG.normal(size=3), RNG.normal(size=3), RNG.normal(size=7)
        m = ServoStatus()
        m.header.stamp.sec, m.header.stamp.nanosec, m.header.frame_id = 4, 5, "camera"
        m.state, m.message = state, message
        m.position_error.x, m.position_error.y, m.position_error.z = map(float, pe)
        m.orientation_error.x, m.orientation_error.y, m.orientation_error.z = map(float, oe)
        m.joint_names = ["S1", "S2", "S3", "E1", "E2", "W1", "W2"]
        m.q_dot_d = qd.tolist()
        m.condition_number, m.velocity_scale = 12.5, 0.75
        data = cdr.servo_status(4, 5, "camera", state, message, pe, oe, m.joint_names, qd, 12.5, 0.75)
        assert same(data, m)
    for valid in (True, False):
        xyz, q, tw, cov = RNG.normal(size=3), RNG.normal(size=4), RNG.normal(size=6), RNG.normal(size=36)
        m = PoseEstimate()
        m.header.stamp.sec, m.header.stamp.nanosec, m.header.frame_id = 7, 999, "camera"
        m.pose.position.x, m.pose.position.y, m.pose.position.z = map(float, xyz)
        m.pose.orientation.x, m.pose.orientation.y, m.pose.orientation.z, m.pose.orientation.w = map(float, q)
        m.fitness, m.generation, m.valid, m.mff_applied = 0.91, 1234, valid, not valid
        m.processing_time, m.dropped_frames, m.estimator = 0.0042, 3, "ga"
        m.target_twist_valid = valid
        (m.target_twist.linear.x, m.target_twist.linear.y, m.target_twist.linear.z) = map(float, tw[:3])
        (m.target_twist.angular.x, m.target_twist.angular.y, m.target_twist.angular.z) = map(float, tw[3:])
        m.target_twist_covariance = cov.tolist()
        m.mff_target_applied = valid
        data = cdr.pose_estimate(
            7, 999, "camera", xyz, q, fitness=0.91, generation=1234, valid=valid, mff_applied=not valid,
            processing_time=0.0042, dropped_frames=3, estimator="ga", target_twist_valid=valid, target_twist=tw,
            target_twist_covariance=cov, mff_target_applied=valid,
        )  # fmt: skip
        assert same(data, m)
