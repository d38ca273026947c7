"""``vs-sim``: the thin ROS 2 node around ``Simulator`` (parameters, messages in and out, the two clocks).

Publishes (stamps are sim time; vs_sim owns ``/clock`` and itself runs on the wall clock)
* ``TOPICS.clock``               rosgraph_msgs/Clock: lockstep, once per frame (sim time only moves with the
  frames: no node reads it between them); realtime, at every joint-state sample
* ``TOPICS.joint_states``        sensor_msgs/JointState (position, velocity, effort = amplifier torque) at
  ``joint_state_rate`` (default: the frame rate)
* at each camera frame t_k, in this order: ``TOPICS.frame_joint_states`` (stamped exactly t_k), the ground
  truth ``TOPICS.gt_w_T_c`` / ``gt_w_T_m`` / ``gt_c_T_m`` (geometry_msgs/PoseStamped, evaluation only), and
  ``TOPICS.left_image`` / ``right_image`` (rgb8) with ``left_info`` / ``right_info``
Subscribes
* ``TOPICS.joint_command``  sensor_msgs/JointState, velocity = q̇_d, header.stamp = the frame it answers
* ``TOPICS.mobile_w_T_m``   geometry_msgs/PoseStamped, only with ``marker_source:=topic``

Lockstep (docs/ARCHITECTURE.md): frame k is published, then the node steps the physics up to t_k +
``command_latency`` (``lockstep_overlap``: what the command cannot change yet) and waits for the command
stamped t_k (frame 0 is re-published every ``startup_republish_period`` until the first answer; later a
missing answer times out after ``lockstep_timeout`` wall seconds and q̇_d = 0 is applied, counted and
logged), applies it at t_k + ``command_latency`` and steps to t_{k+1}; with a moving marker it then waits for
the marker pose stamped t_{k+1} before rendering. The waits are one timer armed at the scheduler's next
deadline, not a poll. Realtime: physics paced to the wall clock (a timer armed at the wall time of the next
joint-state sample or frame, and a catch-up to "now" when a command arrives), frames every 1/``camera_fps``
of sim time, commands applied on arrival, the newest marker pose used.
Bad input (malformed, wrong length, NaN, stale, unexpected stamps) is logged through ``BadInput``
(throttled, counted) and never acted upon, or replaced by q̇_d = 0 as the safety rules say.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path

import rclpy
from geometry_msgs.msg import PoseStamped
from rclpy.clock import Clock as RclClock
from rclpy.clock import ClockType
from rclpy.duration import Duration
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import CameraInfo, Image, JointState

from vs_interfaces import cdr
from vs_interfaces.contract import (
    FRAME_CAMERA,
    FRAME_CAMERA_LEFT,
    FRAME_CAMERA_RIGHT,
    FRAME_WORLD,
    JOINT_NAMES,
    TOPICS,
    qos,
)
from vs_interfaces.conversions import (
    ns_to_stamp,
    pose_to_se3,
    se3_to_pose_stamped_bytes,
    stamp_to_ns,
    stereo_camera_infos,
)
from vs_interfaces.plausibility import check_frame_id, check_marker_in_world, check_stamp_not_negative
from vs_interfaces.ros_main import (
    Deadline,
    NodeHealth,
    SuiteNode,
    declare_parameters,
    given_parameter_names,
    run,
    unmatched_publishers,
)
from vs_interfaces.tf_ros import RobotTfPublisher, frustum_markers
from vs_interfaces.tf_tree import UrdfTree, arm_static_transforms, marker_true_transform

from . import resume, settings
from .core import COMMAND_MESSAGES, REJECTED, CommandStatus, Frame, JointSample, Simulator
from .lockstep import (
    ActionKind,
    DurationStop,
    GateState,
    LockstepScheduler,
    MarkerBuffer,
    Match,
    Next,
    NextKind,
    RealtimePacer,
    StartGate,
)
from .params import SPECS

NODE_NAME = "vs_sim"
FINISH_ACK_TIMEOUT_S = 5.0  # wall s: at the duration, wait this long at most for readers to acknowledge
HOLD_POLL_PERIOD_S = 0.1  # lockstep: wall-clock poll of the graph for lockstep_hold_for_nodes
REALTIME_TICK_MARGIN_S = 2e-4  # realtime: the pacing timer fires this long after the step it waits for is due
STATS_PERIOD_S = 10.0  # wall-clock period of the progress log line
MARKER_POSES_KEPT = 256


class SimNode(SuiteNode):
    def __init__(self):
        super().__init__(NODE_NAME)
        values = declare_parameters(self, SPECS, settings.node_defaults())  # read-only: read once, here
        # ValueError -> "refusing to start", exit code 2
        self.settings = s = settings.build(values, given=given_parameter_names(self))
        self.sim = Simulator(s.config)
        self.lockstep = s.config.clock_mode == "lockstep"
        self.topic_marker = s.marker_source == "topic"
        self.health = NodeHealth(self, self._health_counters)  # /diagnostics
        self.bad = self.health.bad
        self._info_l, self._info_r = stereo_camera_infos(
            self.sim.rig, ns_to_stamp(0), FRAME_CAMERA_LEFT, FRAME_CAMERA_RIGHT
        )
        # publishers
        self._pub_clock = self.create_publisher(Clock, TOPICS.clock, qos("clock"))
        self._pub_js = self.create_publisher(JointState, TOPICS.joint_states, qos("state"))
        # small and one per frame: the "state" QoS's deep history, so that a reader lagging a few frames (the
        # recorder, a test on a loaded machine) loses none (the images' "sensor" depth of 4 is too shallow for that)
        self._pub_frame_js = self.create_publisher(JointState, TOPICS.frame_joint_states, qos("state"))
        self._pub_gt_c = self.create_publisher(PoseStamped, TOPICS.gt_w_T_c, qos("state"))
        self._pub_gt_m = self.create_publisher(PoseStamped, TOPICS.gt_w_T_m, qos("state"))
        self._pub_gt_cm = self.create_publisher(PoseStamped, TOPICS.gt_c_T_m, qos("state"))
        self._pub_img_l = self.create_publisher(Image, TOPICS.left_image, qos("sensor"))
        self._pub_img_r = self.create_publisher(Image, TOPICS.right_image, qos("sensor"))
        self._pub_info_l = self.create_publisher(CameraInfo, TOPICS.left_info, qos("sensor"))
        self._pub_info_r = self.create_publisher(CameraInfo, TOPICS.right_info, qos("sensor"))
        # TF + robot_description, as robot_state_publisher (Pinocchio FK of the URDF the simulator loads)
        self._tf = None
        if values["tf"]:
            tree = UrdfTree(self.sim.world.kinematics.urdf)
            self._tf = RobotTfPublisher(
                self, tree, TOPICS.robot_description, arm_static_transforms(tree, s.config.baseline), ns_to_stamp(0)
            )
            from visualization_msgs.msg import MarkerArray

            self._pub_frustums = self.create_publisher(MarkerArray, TOPICS.camera_frustums, qos("latched"))
            self._pub_frustums.publish(
                frustum_markers(self.sim.rig, (FRAME_CAMERA_LEFT, FRAME_CAMERA_RIGHT), 1.2, ns_to_stamp(0))
            )
        # inputs
        self.create_subscription(JointState, TOPICS.joint_command, self._on_command, qos("command"))
        if self.topic_marker:
            self.create_subscription(PoseStamped, TOPICS.mobile_w_T_m, self._on_marker, qos("state"))
        else:
            self.sim.set_marker_pose(s.w_T_m)
        # a respawned sim goes on from the state its predecessor wrote at its last frame (vs_sim.resume)
        self._state_file = Path(values["state_file"]) if values["state_file"] else None
        if self._state_file is not None and self._state_file.exists():
            state = resume.read(self._state_file)  # ValueError -> "refusing to start"
            self.sim.restore(state)
            self.get_logger().warning(
                f"resuming from {self._state_file}: sim time {state.frame_stamp_ns * 1e-9:.4f} s (frame "
                f"{self.sim.frame_index}), the arm and its commands as they were then"
            )
        # clocks: the decisions are vs_sim.lockstep's (pure); this node only feeds them and acts
        self.scheduler = LockstepScheduler(
            s.lockstep_timeout,
            s.startup_republish_period,
            s.duration,
            topic_marker=self.topic_marker,
            markers_kept=MARKER_POSES_KEPT,
        )
        self._stop = self.scheduler.stop if self.lockstep else DurationStop(s.duration)
        self._markers = self.scheduler.markers if self.lockstep else MarkerBuffer(MARKER_POSES_KEPT)
        self._last_frame: Frame | None = None
        self._last_clock_ns = -1
        self._joint_cache: tuple[int, bytes] = (-1, b"")
        self.frames = 0
        self.holds = 0  # lockstep: holds for lockstep_hold_for_nodes
        self._held_since = 0.0
        # lockstep: a wait answered while held (the loop alive, e.g. a recorder respawning) goes on at the release
        self._at_release: Callable[[], None] | None = None
        self.late_frames = 0  # realtime: frames published more than one frame period after their wall time
        self._running = False  # both modes: physics and frames only after the start gate
        self._wall0 = time.monotonic()
        self._stats_at = self._wall0
        steady = RclClock(clock_type=ClockType.STEADY_TIME)
        if self.lockstep:
            self._deadline = Deadline(self, self._poll_lockstep)  # armed at the scheduler's next deadline
        else:
            self._pacer = RealtimePacer(self.sim.rate)
            self._deadline = Deadline(self, self._tick_realtime)  # armed at the next sample's or frame's wall time
        self.create_timer(STATS_PERIOD_S, self._log_progress, clock=steady)

        c = s.config
        self.get_logger().info(
            f"{c.clock_mode}, physics {self.sim.rate} Hz ({self.sim.steps_per_frame} steps per frame), frames "
            f"{c.camera_fps:g} fps {c.width}x{c.height} (hfov {c.hfov_deg:g} deg, baseline {c.baseline:g} m), "
            f"joint states {c.joint_state_rate:g} Hz, command latency {c.command_latency * 1e3:g} ms, timeout "
            f"{c.command_timeout * 1e3:g} ms; marker "
            + (f"from {TOPICS.mobile_w_T_m}" if self.topic_marker else f"still (from {s.marker_from})")
            + (f"; image effects {c.effects}" if c.effects.active else "")
            + (f"; motion blur {c.blur}" if c.blur.active else "")
            + (f"; lens distortion plumb_bob D = {list(c.distortion)}" if any(c.distortion) else "")
            + (
                f"; {c.hide_target} hidden from {c.hide_interval[0]:g} s to {c.hide_interval[1]:g} s"
                if c.hide_interval
                else ""
            )
        )
        self._start()

    # --- start ---------------------------------------------------------------------------------------------
    def _start(self) -> None:
        if self.settings.startup_settle > 0:
            # startup gate (both clock modes): frame 0 only once every subscriber the graph shows is matched (and
            # stays so); in realtime, sim time starts then too, so a recorder or a recogniser started with the sim
            # sees the run from its first frame
            self._gate = StartGate(
                self.settings.startup_settle, self.settings.startup_timeout, self.settings.startup_wait_for_nodes
            )
            self._gate_timer = self.create_timer(
                0.05, self._poll_start_gate, clock=RclClock(clock_type=ClockType.STEADY_TIME)
            )
            return
        self._start_now()

    def _gate_publishers(self) -> tuple:
        return (
            self._pub_clock,
            self._pub_js,
            self._pub_frame_js,
            self._pub_gt_c,
            self._pub_gt_m,
            self._pub_gt_cm,
            self._pub_img_l,
            self._pub_img_r,
            self._pub_info_l,
            self._pub_info_r,
        )

    def _graph_settled(self) -> bool:
        return not unmatched_publishers(self, self._gate_publishers())

    def _poll_start_gate(self) -> None:
        now = time.monotonic()
        present = [n for n, _ns in self.get_node_names_and_namespaces()]
        state = self._gate.poll(now, present, self._graph_settled)
        if state is GateState.WAITING:
            return
        self.destroy_timer(self._gate_timer)
        if state is GateState.TIMED_OUT:
            self.get_logger().warning(
                f"{self.settings.config.clock_mode}: the graph did not settle within startup_timeout "
                f"{self.settings.startup_timeout:g} s; starting anyway"
            )
        else:
            counts = {p.topic_name: p.get_subscription_count() for p in self._gate_publishers()}
            self.get_logger().info(
                f"{self.settings.config.clock_mode}: graph settled after {self._gate.elapsed(now):.2f} s, "
                f"subscribers per topic: {counts}"
            )
        self._start_now()

    def _start_now(self) -> None:
        self._running = True
        if self.topic_marker:
            self.sim.hide_marker()
        if self.lockstep and self.settings.lockstep_hold_for_nodes:
            self.create_timer(HOLD_POLL_PERIOD_S, self._poll_hold, clock=RclClock(clock_type=ClockType.STEADY_TIME))
        if self.lockstep:
            t0 = self.sim.time_ns()  # 0, or the frame a resumed sim goes on from
            nxt = self.scheduler.start(time.monotonic(), t0)
            if nxt.kind is NextKind.WAIT_MARKER:
                self._publish_clock(t0, force=True)
                self.get_logger().info(
                    f"lockstep: waiting for the marker pose at t = {t0 * 1e-9:g} s on {TOPICS.mobile_w_T_m}"
                )
                self._rearm()
                return
        self._render_and_publish()
        if not self.lockstep:
            self._tick_realtime()  # starts the pacer's wall clock and arms its timer

    # --- outputs -------------------------------------------------------------------------------------------
    def _publish_clock(self, ns: int, *, force: bool = False) -> None:
        if ns == self._last_clock_ns and not force:
            return
        self._last_clock_ns = ns
        self._pub_clock.publish(cdr.clock(*_sec_nanosec(ns)))

    def _joint_bytes(self, s: JointSample) -> bytes:
        """The serialized JointState of a sample (the frame's is also its /joint_states sample: written once)."""
        if self._joint_cache[0] != s.stamp_ns:
            sec, nanosec = _sec_nanosec(s.stamp_ns)
            self._joint_cache = (s.stamp_ns, cdr.joint_state(sec, nanosec, JOINT_NAMES, s.q, s.q_dot, s.tau))
        return self._joint_cache[1]

    def _step_physics(self, advance) -> None:
        """Run ``advance(on_sample)`` (the core's physics) on the core's clock, then publish the joint-state samples
        it passed."""
        samples: list[JointSample] = []
        with self.core_time:
            advance(samples.append)
        for sample in samples:
            self._publish_sample(sample)

    def _publish_sample(self, s: JointSample) -> None:
        self._pub_js.publish(self._joint_bytes(s))
        if not self.lockstep:
            self._publish_clock(s.stamp_ns)

    def _publish_frame(self, f: Frame, *, again: bool = False) -> None:
        stamp = ns_to_stamp(f.stamp_ns)
        sec, nanosec = stamp.sec, stamp.nanosec
        self._publish_clock(f.stamp_ns, force=again)
        self._pub_frame_js.publish(self._joint_bytes(f.joints))
        # What the lockstep chain waits for goes out first (the recogniser starts on the pair at once);
        # TF and ground truth, for viewers, the recorder and evaluation only, follow. The camera infos (small)
        # go just before their images: their publish time is then the frame's, a lower bound of the images'
        # (the analysis measures image -> pose from it, so it must not come after the estimate, which it could
        # on a loaded machine if it followed the images)
        self._info_l.header.stamp = stamp
        self._info_r.header.stamp = stamp
        self._pub_info_l.publish(self._info_l)
        self._pub_info_r.publish(self._info_r)
        self._pub_img_l.publish(cdr.image(sec, nanosec, FRAME_CAMERA_LEFT, f.left))
        self._pub_img_r.publish(cdr.image(sec, nanosec, FRAME_CAMERA_RIGHT, f.right))
        if self._tf is not None:  # the links at exactly the frame's stamp, and the true marker (evaluation only)
            self._tf.send_joints(
                dict(zip(JOINT_NAMES, f.joints.q)), stamp, [] if f.w_T_m is None else [marker_true_transform(f.w_T_m)]
            )
        self._pub_gt_c.publish(se3_to_pose_stamped_bytes(f.w_T_c, sec, nanosec, FRAME_WORLD))
        if f.w_T_m is not None:
            self._pub_gt_m.publish(se3_to_pose_stamped_bytes(f.w_T_m, sec, nanosec, FRAME_WORLD))
            self._pub_gt_cm.publish(se3_to_pose_stamped_bytes(f.c_T_m, sec, nanosec, FRAME_CAMERA))

    def _render_and_publish(self) -> None:
        with self.core_time:
            f = self.sim.render_frame()
        self._last_frame = f
        self.frames += 1
        self._publish_frame(f)
        if self._state_file is not None:
            self._save_state()
        if self.lockstep:
            self.scheduler.frame_published(f.stamp_ns, time.monotonic())
            if self.settings.lockstep_overlap:
                self._step_physics(self.sim.advance_before_command)
            self._rearm()

    def _save_state(self) -> None:
        """The state at this frame to ``state_file`` (a write the OS refuses: said once, then no more)."""
        assert self._state_file is not None
        try:
            resume.write(self._state_file, self.sim.snapshot())
        except OSError as exc:
            self.get_logger().error(f"cannot write state_file {self._state_file}: {exc}; a respawn would start anew")
            self._state_file = None

    # --- lockstep ------------------------------------------------------------------------------------------
    def _advance_lockstep(self) -> None:
        self._step_physics(self.sim.advance_to_next_frame)
        t = self.sim.time_ns()
        self._publish_clock(t)
        self._follow(self.scheduler.advanced(t, time.monotonic()))
        self._rearm()

    def _follow(self, nxt: Next) -> None:
        if nxt.kind is NextKind.FINISHED:
            self._finish()
        elif nxt.kind is NextKind.RENDER:
            if nxt.pose is not None:
                self.sim.set_marker_pose(nxt.pose)
            self._render_and_publish()
        # WAIT_MARKER: _on_marker or the poll's MARKER_TIMEOUT goes on

    def _poll_hold(self) -> None:
        """lockstep_hold_for_nodes: hold while one of them is absent from the graph (vs-run respawning a node)."""
        present = {n for n, _ns in self.get_node_names_and_namespaces()}
        absent = [n for n in self.settings.lockstep_hold_for_nodes if n not in present]
        now = time.monotonic()
        if absent and not self.scheduler.held:
            self.scheduler.hold()
            self._held_since = now
            self.holds += 1
            self.get_logger().warning(
                f"lockstep: holding at {self.sim.time_ns() * 1e-9:.4f} s: node(s) {absent} absent from the graph "
                f"(lockstep_hold_for_nodes)"
            )
        elif not absent and self.scheduler.held:
            self.get_logger().info(
                f"lockstep: released after {now - self._held_since:.2f} s wall: "
                f"{list(self.settings.lockstep_hold_for_nodes)} back in the graph; the awaited frame goes out again"
            )
            self._act(self.scheduler.release(now))
            go_on, self._at_release = self._at_release, None
            if go_on is not None:
                go_on()
        self._rearm()

    def _poll_lockstep(self) -> None:
        self._act(self.scheduler.poll(time.monotonic()))
        self._rearm()

    def _rearm(self) -> None:
        """Lockstep: the one timer of the waits, at the scheduler's next deadline (none: disarmed)."""
        at = self.scheduler.deadline()
        if at is None:
            self._deadline.disarm()
        else:
            self._deadline.arm(max(0.0, at - time.monotonic()))

    def _act(self, actions) -> None:
        for act in actions:
            t = act.stamp_ns
            if act.kind is ActionKind.REPUBLISH_FRAME:
                if self._last_frame is not None:
                    self._publish_frame(self._last_frame, again=True)
            elif act.kind is ActionKind.COMMAND_TIMEOUT:
                self.sim.missed_command(t)
                self._reject(
                    "missed_command",
                    f"no command on {TOPICS.joint_command} answered the frame at "
                    f"{t * 1e-9:.4f} s within lockstep_timeout {self.settings.lockstep_timeout:g} s: "
                    f"proceeding with q_dot_d = 0",
                )
                self._advance_lockstep()
                self._drain_events()
            elif act.kind is ActionKind.REPUBLISH_CLOCK:
                self._publish_clock(t, force=True)
            elif act.kind is ActionKind.MARKER_TIMEOUT:
                self._reject(
                    "missed_marker",
                    f"no marker pose on {TOPICS.mobile_w_T_m} stamped {t * 1e-9:.4f} s "
                    f"within lockstep_timeout {self.settings.lockstep_timeout:g} s: rendering with the "
                    f"newest one",
                )
                self._follow(Next(NextKind.RENDER, t, act.pose))
        if self.lockstep:
            self._rearm()

    # --- realtime ------------------------------------------------------------------------------------------
    def _tick_realtime(self) -> None:
        """Realtime: step the physics to where the wall clock is (publishing the samples and frames on the way),
        then arm the timer at the wall time of the next sample or frame."""
        if self._stop.finished or not self._running:  # not before the start gate opened
            return
        n = self._pacer.steps_due(time.monotonic(), self.sim.step)
        while n > 0:
            k = min(n, self.sim.next_frame_step - self.sim.step)
            self._step_physics(lambda on_sample, k=k: self.sim.advance(k, on_sample))
            n -= k
            if self.sim.at_frame:
                if self._stop.reached(self.sim.time_ns()):
                    self._finish()
                    return
                self._render_and_publish()
                if self._pacer.lateness(time.monotonic(), self.sim.step) > 1.0 / self.settings.config.camera_fps:
                    self.late_frames += 1
        self._drain_events()
        step = self.sim.step
        nxt = min(self.sim.next_frame_step, (step // self.sim.steps_per_sample + 1) * self.sim.steps_per_sample)
        late = self._pacer.lateness(time.monotonic(), nxt)  # negative: that step's wall time is still ahead
        self._deadline.arm(max(0.0, REALTIME_TICK_MARGIN_S - late))

    # --- inputs --------------------------------------------------------------------------------------------
    def _on_command(self, msg: JointState) -> None:
        if self._stop.finished:
            return
        if not self.lockstep:
            self._tick_realtime()  # the physics up to now first: the command applies from its arrival
            if self._stop.finished:
                return
        stamp = stamp_to_ns(msg.header.stamp)
        if self.lockstep:
            m = self.scheduler.command(stamp)
            if m is Match.OLD:  # a late or duplicate answer (e.g. to a re-published frame 0): harmless
                self.get_logger().debug(
                    f"command stamped {stamp * 1e-9:.4f} s answers an earlier frame (now at "
                    f"{self.sim.time_ns() * 1e-9:.4f} s): dropped"
                )
                return
            if m is Match.UNEXPECTED:
                awaiting = self.scheduler.commands.stamp_ns
                self._reject(
                    "unexpected_command",
                    f"command stamped {stamp * 1e-9:.4f} s answers no frame "
                    + (f"(awaiting {awaiting * 1e-9:.4f} s)" if awaiting is not None else "(none awaited)")
                    + ": dropped",
                )
                return
        status, detail = self.sim.submit_command(stamp, msg.name, msg.velocity)
        if status is not CommandStatus.ACCEPTED:
            level = "error" if status in REJECTED else "warn" if status is not CommandStatus.CLAMPED else "info"
            self._reject(
                status.name.lower(), f"{TOPICS.joint_command}: {COMMAND_MESSAGES[status]}: {detail}", level=level
            )
        if status in REJECTED:
            return  # lockstep: keep waiting for a valid answer (or the timeout)
        if self.lockstep:
            self.scheduler.command_accepted()
            if self.scheduler.held:  # a hold stops the clock also while the loop answers (a recorder respawning)
                self._at_release = self._advance_lockstep
            else:
                self._advance_lockstep()
            self._drain_events()

    def _on_marker(self, msg: PoseStamped) -> None:
        try:
            check_frame_id(msg.header.frame_id, FRAME_WORLD, "PoseStamped")
            check_stamp_not_negative(msg.header.stamp.sec, "PoseStamped")
            w_T_m = pose_to_se3(msg.pose, name="marker pose")
            check_marker_in_world(w_T_m, "marker pose")
        except ValueError as exc:
            self._reject("marker_pose", f"{TOPICS.mobile_w_T_m} dropped: {exc}")
            return
        stamp = stamp_to_ns(msg.header.stamp)
        if not self.lockstep:
            self._markers.add(stamp, w_T_m, keep=False)
            self.sim.set_marker_pose(w_T_m)
            return
        nxt = self.scheduler.marker(stamp, w_T_m)
        if nxt is not None and self.scheduler.held:
            self._at_release = lambda: self._follow(nxt)
        elif nxt is not None:
            self._follow(nxt)
        self._rearm()

    # --- housekeeping --------------------------------------------------------------------------------------
    def _reject(self, kind: str, detail: str, level: str = "warn") -> None:
        self.bad.reject(kind, detail, level=level)

    def _drain_events(self) -> None:
        for kind, detail in self.sim.events:
            self._reject(kind, detail)
        self.sim.events.clear()

    def _finish(self) -> None:
        self._deadline.disarm()
        self.get_logger().info(f"duration {self.settings.duration:g} s reached: {self._summary()}; shutting down")
        # the last samples are still in flight: shutting down at once destroys the writers before every
        # reliable reader (a recorder) has them; wait (bounded) until each is acknowledged
        deadline = time.monotonic() + FINISH_ACK_TIMEOUT_S
        for pub in self.publishers:
            left = deadline - time.monotonic()
            if left <= 0 or not pub.wait_for_all_acked(Duration(nanoseconds=int(left * 1e9))):
                self.get_logger().warning(
                    f"{pub.topic_name}: not every sample acknowledged within {FINISH_ACK_TIMEOUT_S:g} s of the end"
                )
        rclpy.try_shutdown(context=self.context)

    def _summary(self) -> str:
        wall = time.monotonic() - self._wall0
        t = self.sim.time_ns() * 1e-9
        st = self.sim.stats
        return (
            f"sim {t:.2f} s in {wall:.1f} s wall (x{t / wall if wall > 0 else 0:.2f}), {self.frames} frames, "
            f"missed commands {st['missed']}, stale stops {st['stale_stop']}, bad inputs {self.bad.total()}, "
            f"late answers dropped {self.scheduler.late_commands}"
            + (f", holds {self.holds}" if self.settings.lockstep_hold_for_nodes else "")
            + ("" if self.lockstep else f", late frames {self.late_frames}, slipped frames {self._slipped_frames()}")
        )

    def _slipped_frames(self) -> int:
        """Realtime: frames' worth of sim time the pacer dropped to stay on the wall clock (0 in lockstep)."""
        pacer = getattr(self, "_pacer", None)
        return 0 if pacer is None else int(round(pacer.slipped * self.settings.config.camera_fps))

    def _health_counters(self) -> dict[str, int]:
        st = self.sim.stats
        return {
            "late_commands": self.scheduler.late_commands,
            "frames": self.frames,
            "late_frames": self.late_frames,
            "holds": self.holds,
            "slipped_frames": self._slipped_frames(),
            "missed_commands": st["missed"],
            "stale_stops": st["stale_stop"],
        }

    def _log_progress(self) -> None:
        if not self._stop.finished:
            self.get_logger().info(self._summary())

    def close(self) -> None:
        # after shutdown the node's /rosout publisher is gone: log through a plain logger
        rclpy.logging.get_logger(f"{NODE_NAME}.exit").info(f"stopping: {self._summary()}")
        self.sim.close()


def _sec_nanosec(ns: int) -> tuple[int, int]:
    return int(ns // 1_000_000_000), int(ns % 1_000_000_000)


def main(args: list[str] | None = None) -> int:
    return run(SimNode, args, sim_time=False)  # vs_sim owns /clock: its own timers run on the wall clock


if __name__ == "__main__":
    raise SystemExit(main())
