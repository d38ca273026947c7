"""vs-mobile-target alone, as a real process over DDS: the test process plays vs_sim's part and drives
``/clock`` in lockstep (publish t_k, wait for the robot's answer stamped exactly t_k)."""

from __future__ import annotations

import itertools
import math
from collections import defaultdict

import numpy as np
import pinocchio as pin
import pytest
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Odometry
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState

from vs_interfaces.contract import FRAME_MOBILE_BASE, FRAME_ODOM, FRAME_WORLD, R_T_M, TOPICS, qos
from vs_interfaces.conversions import ns_to_stamp, pose_to_se3, stamp_to_ns

pytestmark = pytest.mark.graph

REFUSED = itertools.count()  # node names of the refused starts (one graph for all: each its own log)
OUTPUTS = {
    TOPICS.mobile_w_T_m: PoseStamped,
    TOPICS.gt_w_T_r: PoseStamped,
    TOPICS.mobile_odom: Odometry,
    TOPICS.mobile_joint_states: JointState,
}


class ClockDriver:
    """Publishes /clock and collects every output of the robot by stamp."""

    def __init__(self, g):
        self.g = g
        self.got: dict[str, dict[int, list]] = {t: defaultdict(list) for t in OUTPUTS}
        self.subs = [
            g.node.create_subscription(T, topic, self._cb(topic), qos("state")) for topic, T in OUTPUTS.items()
        ]
        self.pub = g.publisher(TOPICS.clock, Clock, qos("clock"))
        g.spin_until(
            lambda: self.pub.get_subscription_count() >= 1 and all(s.get_publisher_count() >= 1 for s in self.subs),
            timeout=90,
            what="vs-mobile-target to match /clock and its outputs",
        )
        self._handshake()

    def _handshake(self, attempts: int = 60) -> None:
        """Our ends have matched, the robot's may not have yet: a message either way before its reader (or
        writer) has matched ours is lost (volatile). So t = 0 is re-sent each second until the robot's answer
        arrives -- it answers a repeated stamp again without stepping -- and that answer is then forgotten."""
        answered = lambda: all(self.got[t].get(0) for t in OUTPUTS)  # noqa: E731
        for _ in range(attempts - 1):
            self.tick(0, answered=False)
            try:
                self.g.spin_until(answered, timeout=1.0, what="the robot's answer to /clock 0")
                break
            except AssertionError:
                assert all(n.alive() for n in self.g.nodes.values()), "a node died during the /clock handshake"
        else:
            self.tick(0, timeout=1.0)  # the last attempt fails with the harness' node summary
        self.clear()

    def _cb(self, topic):
        def cb(msg):
            self.got[topic][stamp_to_ns(msg.header.stamp)].append(msg)

        return cb

    def clear(self):
        for d in self.got.values():
            d.clear()

    def tick(self, t_ns: int, *, answered: bool = True, timeout: float = 30.0):
        msg = Clock()
        msg.clock = ns_to_stamp(t_ns)
        self.pub.publish(msg)
        if answered:
            self.g.spin_until(
                lambda: all(self.got[t].get(t_ns) for t in OUTPUTS),
                timeout=timeout,
                what=f"the robot's outputs stamped {t_ns} ns",
            )


def _yaw(pose_msg) -> float:
    R = pose_to_se3(pose_msg).rotation
    return math.atan2(R[1, 0], R[0, 0])


def _exact(m: PoseStamped) -> tuple:
    p, q = m.pose.position, m.pose.orientation
    return (p.x, p.y, p.z, q.x, q.y, q.z, q.w)


def test_turn_follows_theta_d_every_clock_answered_and_a_backward_jump_replays(ros_graph):
    g = ros_graph
    delay, period, amp = 0.5, 10.0, math.radians(8.0)
    node = g.start_node(
        "vs-mobile-target",
        name="mobile",
        params={"profile": "turn", "start_delay": delay, "turn_period": period, "turn_amplitude_deg": 8.0},
    )
    clock = ClockDriver(g)
    stamps = [k * 50_000_000 for k in range(0, 221)]  # 20 Hz for 11 s of sim time
    for t in stamps:
        clock.tick(t)
    g.spin_for(0.5)
    # exactly one answer per clock on every topic, stamped exactly like it
    for topic in OUTPUTS:
        assert sorted(clock.got[topic]) == stamps, topic
        assert all(len(v) == 1 for v in clock.got[topic].values()), topic
    first_run = {t: _exact(clock.got[TOPICS.mobile_w_T_m][t][0]) for t in stamps}

    # the true heading follows θ_d = a sin(2π(t - delay)/T) (Eq. 21), through the robot's odometry loop
    err_true, err_odo, odo_vs_true = [], [], []
    for t in stamps:
        ts = t * 1e-9
        theta_d = amp * math.sin(2 * math.pi * (ts - delay) / period) if ts >= delay else 0.0
        gt = clock.got[TOPICS.gt_w_T_r][t][0]
        odo = clock.got[TOPICS.mobile_odom][t][0]
        w_T_m = pose_to_se3(clock.got[TOPICS.mobile_w_T_m][t][0].pose)
        w_T_r = pose_to_se3(gt.pose)
        assert gt.header.frame_id == FRAME_WORLD
        assert (odo.header.frame_id, odo.child_frame_id) == (FRAME_ODOM, FRAME_MOBILE_BASE)
        assert np.allclose((w_T_r * pin.SE3(R_T_M)).homogeneous, w_T_m.homogeneous, atol=1e-9)  # Eq. (25)
        yaw_true = _yaw(gt.pose)
        yaw_odo = _yaw(odo.pose.pose)
        err_true.append(math.degrees(theta_d - yaw_true))
        err_odo.append(math.degrees(theta_d - yaw_odo))
        odo_vs_true.append(math.degrees(yaw_odo - yaw_true))
    # predicted lag at the peak rate a·2π/T = 5.0 deg/s: θ̇_d·b/(2 kp) = 0.43 deg
    assert max(map(abs, err_true)) < 0.8, max(map(abs, err_true))
    assert max(map(abs, err_odo)) < 0.8
    assert max(map(abs, odo_vs_true)) < 0.1
    peak = max(_yaw(clock.got[TOPICS.gt_w_T_r][t][0].pose) for t in stamps)
    assert peak == pytest.approx(amp, abs=math.radians(0.8))
    js = clock.got[TOPICS.mobile_joint_states][stamps[-1]][0]
    assert list(js.name) == ["wheel_left_joint", "wheel_right_joint"]
    assert len(js.position) == len(js.velocity) == len(js.effort) == 2
    # turning on the spot: opposite wheel angles
    assert js.position[0] == pytest.approx(-js.position[1], abs=0.01)

    # a /clock far ahead of the robot's world (max_clock_jump, 300 s) is dropped with a log line, not stepped to
    clock.tick(stamps[-1] + 1000 * 1_000_000_000, answered=False)
    g.spin_for(1.0)
    assert node.alive() and "[clock]" in node.log_path.read_text()
    assert max(clock.got[TOPICS.mobile_w_T_m]) == stamps[-1]  # nothing answered it

    # the clock jumps back to 0: the world resets and replays the first run bit for bit
    clock.clear()
    replay = stamps[:41]
    for t in replay:
        clock.tick(t)
    assert {t: _exact(clock.got[TOPICS.mobile_w_T_m][t][0]) for t in replay} == {t: first_run[t] for t in replay}
    log = node.log_path.read_text()
    assert "jumped backwards" in log and "reset #1" in log


@pytest.mark.parametrize(
    "params,message",
    [
        ({"profile": "zigzag"}, "profile = 'zigzag' is unknown"),
        ({"profile": "turn", "turn_period": -40.0}, "turn_period"),
    ],
)
def test_invalid_parameters_refuse_to_start(shared_ros_graph, params, message):
    """Each node exits at once: the cases share one graph (each node its own name, so its own log)."""
    node = shared_ros_graph.run_to_exit("vs-mobile-target", params, name=f"mobile{next(REFUSED)}")
    assert node.returncode == 2
    log = node.log_path.read_text()
    assert "refusing to start: parameter " in log and message in log, log  # the one format of every refusal
