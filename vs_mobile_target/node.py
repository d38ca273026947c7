"""``vs-mobile-target``: the thin ROS 2 node around ``MobileTarget`` (parameters, /clock in, poses out).

For every ``/clock`` it receives it advances the robot's own world to that time and publishes, stamped
with exactly that clock time (copied, never computed):

* ``TOPICS.mobile_w_T_m``  geometry_msgs/PoseStamped, ʷT_M — the marker the robot carries (vs_sim places the
  marker with it; in lockstep it waits for the one stamped like the frame it is about to render)
* ``TOPICS.gt_w_T_r``      geometry_msgs/PoseStamped, ʷT_R — ground truth, for evaluation only
* ``TOPICS.mobile_odom``   nav_msgs/Odometry, wheel odometry (frame ``odom`` = ʷT_R(0), child ``mobile_base``)
* ``TOPICS.mobile_joint_states``  sensor_msgs/JointState of the two wheels

Nothing is published before the first /clock. A /clock earlier than the previous one resets the world
(one log line) and replays from t = 0; a malformed or implausible /clock (``TrustedClock``: negative, a
nanosec >= 1e9, a jump of more than ``MAX_CLOCK_JUMP_NS``) is logged (throttled) and dropped.

With ``use_sim_time:=false`` (running alone, no vs_sim) the node steps its world on the wall clock
instead: every 1/``control_rate`` s (steady clock) it advances to the wall time elapsed since its first tick
and publishes, stamped with the node's (system) clock; /clock is not subscribed then.
"""

from __future__ import annotations

import time

from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Odometry
from rclpy.clock import Clock as RclClock
from rclpy.clock import ClockType
from sensor_msgs.msg import JointState

from vs_interfaces.contract import FRAME_MOBILE_BASE, FRAME_ODOM, FRAME_WORLD, TOPICS, qos
from vs_interfaces.conversions import arrays_to_joint_state, se3_to_pose, se3_to_pose_stamped, stamp_to_ns
from vs_interfaces.plausibility import check_nanosec
from vs_interfaces.ros_main import NodeHealth, SuiteNode, TrustedClock, declare_parameters, run
from vs_interfaces.tf_ros import RobotTfPublisher
from vs_interfaces.tf_tree import UrdfTree, mobile_static_transforms, odom_transform

from . import settings
from .drive import URDF_PATH, WHEEL_JOINTS
from .params import SPECS
from .target import NS_PER_S, MobileTarget, TargetStatus

NODE_NAME = "vs_mobile_target"
CATCH_UP_LOG_S = 1.0  # log when one /clock makes the world catch up more than this much sim time


class MobileTargetNode(SuiteNode):
    def __init__(self):
        super().__init__(NODE_NAME)
        values = declare_parameters(self, SPECS, settings.node_defaults())  # read-only: read once, here
        s = settings.build(values)  # ValueError -> "refusing to start", exit 2
        config = s.config
        self.core = MobileTarget(config)
        self.health = NodeHealth(self, lambda: {"resets": self.core.resets})  # /diagnostics
        self.bad = self.health.bad
        self._status: TargetStatus | None = None
        self._pub_w_T_m = self.create_publisher(PoseStamped, TOPICS.mobile_w_T_m, qos("state"))
        self._pub_w_T_r = self.create_publisher(PoseStamped, TOPICS.gt_w_T_r, qos("state"))
        self._pub_odom = self.create_publisher(Odometry, TOPICS.mobile_odom, qos("state"))
        self._pub_joints = self.create_publisher(JointState, TOPICS.mobile_joint_states, qos("state"))
        self._tf = None
        if s.tf:  # robot_state_publisher for the robot's URDF; odom -> mobile_base as a base driver does
            tree = UrdfTree(URDF_PATH)
            self._tf = RobotTfPublisher(
                self, tree, TOPICS.mobile_robot_description, mobile_static_transforms(tree, config.w_T_r0)
            )
        self.sim_time = bool(self.get_parameter("use_sim_time").value)
        self._wall0: int | None = None
        if self.sim_time:  # the node's one /clock reader: implausible clocks never reach the world
            self.clock = TrustedClock(self, self.bad, on_clock=self._on_clock)
        else:  # alone: the world runs on the wall clock
            self.create_timer(
                1.0 / config.control_rate, self._on_wall_tick, clock=RclClock(clock_type=ClockType.STEADY_TIME)
            )
        p = config.profile
        w = config.w_T_r0.translation
        self.get_logger().info(
            f"profile {p.name} (start delay {p.start_delay:g} s), placed at x={w[0]:.3f} y={w[1]:.3f} m "
            f"yaw={values['initial_yaw_deg']:g} deg, physics {config.physics_rate:g} Hz, control "
            f"{config.control_rate:g} Hz; "
            + (f"waiting for {TOPICS.clock}" if self.sim_time else "use_sim_time false: running on the wall clock")
        )

    def _on_clock(self, msg) -> None:
        try:
            check_nanosec(msg.clock.nanosec, "Clock.clock")
        except ValueError as exc:
            self.bad.reject("clock", f"{TOPICS.clock} dropped: {exc}")
            return
        self._advance(stamp_to_ns(msg.clock), msg.clock, TOPICS.clock)

    def _on_wall_tick(self) -> None:
        now = time.monotonic_ns()
        if self._wall0 is None:
            self._wall0 = now
        self._advance(now - self._wall0, self.get_clock().now().to_msg(), "wall clock tick")

    def _advance(self, t_ns: int, stamp, source: str) -> None:
        """Step the world to ``t_ns`` and publish its state stamped ``stamp``."""
        first = self.core.last_stamp_ns is None and self.core.resets == 0
        try:
            with self.core_time:
                state = self.core.advance_to(t_ns)
        except ValueError as exc:
            self.bad.reject("clock", f"{source} dropped: {exc}")
            return
        log = self.get_logger()
        if first:
            log.info(f"first {source} at t = {t_ns / NS_PER_S:.6f} s: publishing the robot's poses")
        if state.status == TargetStatus.RESET:
            log.warning(f"{state.message}; reset #{self.core.resets}")
        elif state.status != self._status:
            log.info(f"t = {t_ns / NS_PER_S:.3f} s: {state.status.name}: {state.message}")
            self._status = state.status
        if state.steps > CATCH_UP_LOG_S * self.core.config.rate:
            log.info(
                f"caught up {state.steps / self.core.config.rate:.3f} s of sim time "
                f"({state.steps} physics steps) for one {source}"
            )
        self._pub_w_T_m.publish(se3_to_pose_stamped(state.w_T_m, stamp, FRAME_WORLD))  # Eq. (25)
        self._pub_w_T_r.publish(se3_to_pose_stamped(state.w_T_r, stamp, FRAME_WORLD))
        self._pub_odom.publish(self._odometry_msg(state, stamp))
        self._pub_joints.publish(
            arrays_to_joint_state(
                stamp,
                names=WHEEL_JOINTS,
                position=state.wheels.position,
                velocity=state.wheels.velocity,
                effort=state.wheels.effort,
                frame_id=FRAME_MOBILE_BASE,
            )
        )
        if self._tf is not None:
            self._tf.send_joints(
                dict(zip(WHEEL_JOINTS, state.wheels.position)), stamp, [odom_transform(state.odometry.odom_T_r())]
            )

    @staticmethod
    def _odometry_msg(state, stamp) -> Odometry:
        odo = state.odometry
        m = Odometry()
        m.header.stamp = stamp
        m.header.frame_id = FRAME_ODOM
        m.child_frame_id = FRAME_MOBILE_BASE
        m.pose.pose = se3_to_pose(odo.odom_T_r())
        m.twist.twist.linear.x = odo.v  # in child_frame_id (Σ_R), as REP 105 / nav_msgs say
        m.twist.twist.angular.z = odo.omega
        return m

    def close(self) -> None:
        self.core.close()


def main(args: list[str] | None = None) -> int:
    return run(MobileTargetNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
