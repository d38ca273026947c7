"""``vs-servo``: the thin ROS 2 node around ``ServoController`` (parameters, messages in and out).

Subscribes
* ``TOPICS.pose_estimate``       vs_interfaces/PoseEstimate, ᶜT_M — one control cycle per estimate
* ``TOPICS.frame_joint_states``  sensor_msgs/JointState stamped at each camera frame (exact match preferred)
* ``TOPICS.joint_states``        sensor_msgs/JointState (fallback: nearest within ``joint_state_tolerance``);
  subscribed only until the first frame joint state arrives, and again once an estimate finds none
* ``TOPICS.servo_goal``          geometry_msgs/PoseStamped ᶜᵈT_M (used when ``goal_mode:=topic``)

Publishes, for every estimate (also while holding: q̇_d = 0, so that vs_sim's lockstep can proceed)
* ``TOPICS.joint_command``  sensor_msgs/JointState: name = JOINT_NAMES, velocity = q̇_d (Eq. 12),
  header.stamp = the estimate's stamp (the frame it answers)
* ``TOPICS.servo_status``   vs_interfaces/ServoStatus with the same stamp (state, message, pose error,
  q̇_d, condition number, velocity scale)
* ``TOPICS.servo_active_goal``  geometry_msgs/PoseStamped, the goal ᶜᵈT_M(t) used for that frame, same stamp
  (frame_id ``camera``: the pose is Σ_M in the *desired* camera frame Σ_Cd); not published before a goal exists
When no estimate has come for longer than ``estimate_timeout`` (sim time) a throttled log line says so
(nothing is published then: a status answers one estimate; vs_sim zeroes a stale command itself).

An estimate whose frame joint state has not arrived yet waits for it up to ``joint_state_wait`` (wall
clock, one timer armed for it: in lockstep sim time stands still until we answer); then the nearest /joint_states within
``joint_state_tolerance`` is used, or the cycle is answered with q̇_d = 0 (WAITING). ʷR_C and ʷJ_C come
from the forward kinematics of the measured q (Pinocchio on the suite's URDF), never from ground truth.
A malformed message is logged (throttled, ``BadInput``) and dropped; a malformed estimate is still
answered, with q̇_d = 0 and state STOPPED. Parameters are read at start (changing them later is refused).
"""

from __future__ import annotations

import time

import numpy as np
from geometry_msgs.msg import PoseStamped
from sensor_msgs.msg import JointState

from vs_interfaces import cdr
from vs_interfaces.contract import FRAME_CAMERA, JOINT_NAMES, TOPICS, qos
from vs_interfaces.conversions import (
    joint_state_to_arrays,
    pose_to_se3,
    se3_to_pose_stamped_bytes,
    stamp_to_ns,
)
from vs_interfaces.kinematics import ArmKinematics
from vs_interfaces.msg import PoseEstimate, ServoStatus
from vs_interfaces.plausibility import (
    check_frame_id,
    check_joint_state,
    check_marker_in_camera,
    check_nanosec,
    check_not_future,
    check_stamp_not_negative,
)
from vs_interfaces.ros_main import Deadline, NodeHealth, SuiteNode, TrustedClock, declare_parameters, run

from . import settings
from .control import ServoController, ServoResult, StatusCode
from .goals import GoalSample, TopicGoal
from .joint_matching import Answer, JointStateMatcher
from .params import SPECS

NODE_NAME = "vs_servo"
FRAME_STATES_KEPT = 120  # frame joint states remembered (by stamp)
JOINT_STATES_KEPT_S = 1.0  # /joint_states history kept for the fallback [s sim time]


class ServoNode(SuiteNode):
    def __init__(self):
        super().__init__(NODE_NAME)
        self.kin = ArmKinematics()
        # read-only: read once, here (the URDF's joint velocity limits are the default)
        declared = declare_parameters(self, SPECS, settings.node_defaults())
        s = settings.build(declared)  # ValueError -> "refusing to start", exit code 2
        self.values = values = s.values
        self.ctrl = ServoController(s.params, jacobian_fn=self.kin.w_J_c)
        self.goal = s.goal
        self.health = NodeHealth(self, lambda: {"cycles": self.cycles})  # /diagnostics
        self.bad = self.health.bad
        self.clock = TrustedClock(self, self.bad)  # "now" from plausible /clocks only (kind ``clock``)
        self.matcher = JointStateMatcher(
            values["joint_state_wait"],
            values["joint_state_tolerance"],
            frame_states_kept=FRAME_STATES_KEPT,
            history_s=JOINT_STATES_KEPT_S,
        )
        self._last_estimate_ns: int | None = None
        self._state: StatusCode | None = None
        self.cycles = 0

        self._pub_cmd = self.create_publisher(JointState, TOPICS.joint_command, qos("command"))
        self._pub_status = self.create_publisher(ServoStatus, TOPICS.servo_status, qos("state"))
        self._pub_goal = self.create_publisher(PoseStamped, TOPICS.servo_active_goal, qos("state"))
        self.create_subscription(PoseEstimate, TOPICS.pose_estimate, self._on_estimate, qos("state"))
        self.create_subscription(JointState, TOPICS.frame_joint_states, self._on_frame_joint_state, qos("sensor"))
        self._fallback_sub = None  # /joint_states: only while no frame joint state comes
        self._subscribe_fallback("no frame joint state yet")
        if isinstance(self.goal, TopicGoal):
            self.create_subscription(PoseStamped, TOPICS.servo_goal, self._on_goal, qos("state"))
        self._pending_deadline = Deadline(self, self._check_pending)  # armed while an estimate waits for its q
        self.create_timer(0.5, self._watchdog)  # sim time
        self.get_logger().info(
            f"goal {values['goal_mode']}"
            + (f" {values['goal_c_psi_m']}" if values["goal_mode"] == "constant" else "")
            + f"; feedforward {values['feedforward']}"
            + f"; K_Pp={values['k_pp']:g} K_Vp={values['k_vp']:g} K_Po={values['k_po']:g} K_Vo={values['k_vo']:g}"
            f"; waiting for {TOPICS.pose_estimate}"
        )

    # --- inputs --------------------------------------------------------------------------------------------
    def _on_frame_joint_state(self, msg: JointState) -> None:
        q = self._joint_positions(msg, "frame_joint_state", TOPICS.frame_joint_states)
        if q is not None:
            if self._fallback_sub is not None:
                self.destroy_subscription(self._fallback_sub)
                self._fallback_sub = None
                self.get_logger().info(
                    f"frame joint states arrive on {TOPICS.frame_joint_states}: {TOPICS.joint_states} (the fallback) "
                    "is no longer subscribed"
                )
            self._answer(self.matcher.add_frame_state(stamp_to_ns(msg.header.stamp), q))

    def _subscribe_fallback(self, why: str) -> None:
        if self._fallback_sub is None:
            self._fallback_sub = self.create_subscription(
                JointState, TOPICS.joint_states, self._on_joint_state, qos("state")
            )
            self.get_logger().info(f"{why}: subscribing to {TOPICS.joint_states} (the fallback)")

    def _on_joint_state(self, msg: JointState) -> None:
        q = self._joint_positions(msg, "joint_state", TOPICS.joint_states)
        if q is not None:
            self.matcher.add_joint_state(stamp_to_ns(msg.header.stamp), q)

    def _joint_positions(self, msg: JointState, kind: str, topic: str) -> np.ndarray | None:
        """q from a JointState, or None (rejected as ``kind``, logged) when any field it carries is malformed
        (non-finite, wrong length) or q / q̇ are implausible for the arm."""
        try:
            return self._checked_positions(msg)
        except ValueError as exc:
            self.bad.reject(kind, f"{topic} dropped: {exc}")
            return None

    def _checked_positions(self, msg: JointState) -> np.ndarray:
        fields = ("position",) + (("velocity",) if len(msg.velocity) else ()) + (("effort",) if len(msg.effort) else ())
        a = joint_state_to_arrays(msg, fields=fields)
        check_joint_state(
            a["position"], a.get("velocity"), self.kin.lower, self.kin.upper, self.kin.velocity_limits, JOINT_NAMES
        )
        return a["position"]

    def _on_goal(self, msg: PoseStamped) -> None:
        try:
            check_frame_id(msg.header.frame_id, FRAME_CAMERA, "PoseStamped", meaning="cd_T_m")
            check_stamp_not_negative(msg.header.stamp.sec, "PoseStamped")
            check_nanosec(msg.header.stamp.nanosec, "PoseStamped.header.stamp")
            check_not_future(stamp_to_ns(msg.header.stamp), self.clock.now_ns(), "servo goal")
            cd_T_m = pose_to_se3(msg.pose, name="servo goal pose")
            check_marker_in_camera(cd_T_m, "servo goal pose")
        except ValueError as exc:
            self.bad.reject("goal", f"{TOPICS.servo_goal} dropped: {exc}")
            return
        ns = stamp_to_ns(msg.header.stamp) or self.clock.now_ns()  # unstamped: now
        self.goal.update(cd_T_m, ns * 1e-9)

    def _on_estimate(self, msg: PoseEstimate) -> None:
        ns = stamp_to_ns(msg.header.stamp)
        self._last_estimate_ns = ns
        self._answer(self.matcher.add_estimate(ns, msg, time.monotonic()))

    def _check_pending(self) -> None:
        self._answer(self.matcher.poll(time.monotonic()))

    def _answer(self, answers: list[Answer]) -> None:
        for a in answers:
            if a.source != "frame":  # an estimate without its frame joint state: the fallback is needed again
                self._subscribe_fallback(f"no frame joint state for the estimate stamped {a.stamp_ns * 1e-9:.6f} s")
            if a.q is not None:
                self._cycle(a.item, a.q)
                continue
            self.bad.reject(
                "no_joint_state",
                f"no joint state for the estimate stamped {a.stamp_ns * 1e-9:.6f} s "
                f"(none on {TOPICS.frame_joint_states}, none on {TOPICS.joint_states} within "
                f"{self.values['joint_state_tolerance']:g} s): answering q_dot_d = 0",
            )
            self._publish(
                a.item.header.stamp,
                self.ctrl.zero_result(StatusCode.WAITING, "no joint state for this frame"),
                self.goal.sample(a.stamp_ns * 1e-9),
            )
        at = self.matcher.deadline()
        if at is None:
            self._pending_deadline.disarm()
        else:
            self._pending_deadline.arm(max(0.0, at - time.monotonic()))

    # --- one control cycle ---------------------------------------------------------------------------------
    def _cycle(self, est: PoseEstimate, q: np.ndarray) -> None:
        stamp = est.header.stamp
        stamp_s = stamp_to_ns(stamp) * 1e-9
        try:
            check_frame_id(est.header.frame_id, FRAME_CAMERA, "PoseEstimate", meaning="c_T_m")
            c_T_m = pose_to_se3(est.pose, name="PoseEstimate.pose")
            check_marker_in_camera(c_T_m, "PoseEstimate.pose")
            if not np.isfinite(est.fitness):
                raise ValueError(f"PoseEstimate.fitness is not finite: {est.fitness}")
        except ValueError as exc:
            self.bad.reject("estimate", f"{TOPICS.pose_estimate} rejected: {exc}; answering q_dot_d = 0")
            self.ctrl.reset()
            self._publish(
                stamp, self.ctrl.zero_result(StatusCode.STOPPED, f"estimate rejected: {exc}"), self.goal.sample(stamp_s)
            )
            return
        now_ns = self.clock.now_ns()
        target_twist = self._target_twist(est)
        with self.core_time:
            w_T_c = self.kin.w_T_c(q)  # from the measured joint angles (legitimate, not ground truth)
            goal = self.goal.sample(stamp_s)
            result = self.ctrl.step(
                c_T_m,
                stamp_s,
                goal,
                q,
                w_T_c.rotation,
                self.kin.w_J_c(q),
                valid=bool(est.valid),
                fitness=float(est.fitness),
                now_s=now_ns * 1e-9 if now_ns > 0 else None,
                target_twist=target_twist,
            )
        self._publish(stamp, result, goal)

    def _target_twist(self, est: PoseEstimate) -> np.ndarray | None:
        """[ʷṙ_M; ʷω_M] from the estimate's target_twist fields when it is valid and plausible (else None:
        the feed-forward keeps only its goal term)."""
        if self.values["feedforward"] != "goal_target" or not est.target_twist_valid:
            return None
        t = est.target_twist
        tw = np.array([t.linear.x, t.linear.y, t.linear.z, t.angular.x, t.angular.y, t.angular.z], dtype=float)
        if not np.all(np.isfinite(tw)) or np.linalg.norm(tw[:3]) > self.values["max_target_speed"]:
            self.bad.reject(
                "target_twist",
                f"PoseEstimate.target_twist {tw.tolist()} is not finite or faster than "
                f"max_target_speed {self.values['max_target_speed']:g} m/s: ignored",
            )
            return None
        return tw

    def _publish(self, stamp, r: ServoResult, goal: GoalSample | None) -> None:
        self.cycles += 1
        sec, nanosec = int(stamp.sec), int(stamp.nanosec)
        # the messages' bytes, written directly (vs_interfaces.cdr)
        self._pub_cmd.publish(cdr.joint_state(sec, nanosec, JOINT_NAMES, velocity=r.q_dot_d))
        self._pub_status.publish(
            cdr.servo_status(
                sec,
                nanosec,
                FRAME_CAMERA,
                int(r.status),
                r.message,
                r.position_error,
                r.orientation_error,
                JOINT_NAMES,
                r.q_dot_d,
                float(r.condition_number),
                float(r.velocity_scale),
            )
        )
        if goal is not None:
            self._pub_goal.publish(se3_to_pose_stamped_bytes(goal.cd_T_m, sec, nanosec, FRAME_CAMERA))
        if r.status != self._state:  # one line per change of state (rclpy: one severity per call site)
            line = f"t = {stamp_to_ns(stamp) * 1e-9:.3f} s: {r.status.name}: {r.message}"
            if r.status in (StatusCode.STOPPED, StatusCode.HOLDING_LOST_TARGET):
                self.get_logger().warning(line)
            else:
                self.get_logger().info(line)
            self._state = r.status

    def _watchdog(self) -> None:
        """Log (throttled) when estimates have stopped coming; nothing is published (a status is one per
        answered estimate, stamped with its frame, and vs_sim zeroes a stale command itself)."""
        now_ns = self.clock.now_ns()
        if self._last_estimate_ns is None:
            self.bad.reject("no_estimate", f"no estimate on {TOPICS.pose_estimate} yet")
        elif now_ns - self._last_estimate_ns > self.values["estimate_timeout"] * 1e9:
            age = (now_ns - self._last_estimate_ns) * 1e-9
            self.bad.reject("estimate_stale", f"no estimate on {TOPICS.pose_estimate} for {age:.2f} s (sim time)")


def main(args: list[str] | None = None) -> int:
    return run(ServoNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
