"""``vs-recognition``: the thin ROS 2 node around the recogniser cores (parameters, messages in and out).

Subscribes (QoS ``sensor``)
* ``TOPICS.left_image`` / ``right_image``   sensor_msgs/Image rgb8 (bgr8 accepted), paired by exact stamp (taken
  raw and read in place)
* ``TOPICS.left_info`` / ``right_info``     sensor_msgs/CameraInfo (the newest pair defines the rig)
* ``TOPICS.frame_joint_states``             sensor_msgs/JointState stamped exactly at each frame (q, q̇
  for MFF)
Publishes
* ``TOPICS.pose_estimate``      vs_interfaces/PoseEstimate for every processed pair (QoS ``state``):
  header.stamp = the pair's stamp, frame_id = ``FRAME_CAMERA``, pose = ᶜT_M of the best individual;
  target_twist (+ covariance, target_twist_valid): the marker's own twist in Σ_W from the target-motion
  filter (``target_motion``), fed with ʷT_C(q_k) ᶜT̂_M from the frame joint state of the same stamp; only its
  significant part (``target_motion.shrink_twist``): this is what MFF and the servo feed forward
* ``TOPICS.recognition_debug``  sensor_msgs/Image, the left image with the estimated model drawn in
  (``debug_image:=true`` only)

Threads: the subscription callbacks only pair stamps and store messages; a completed pair goes into a
newest-wins slot that one worker thread drains (convert, MFF, one generation, publish). When pairs
arrive faster than the GA serves them, the worker takes the newest and the skipped ones are counted in
``PoseEstimate.dropped_frames``; in lockstep (vs_sim waits for each answer) every pair is processed.

A pair re-sent with the stamp of the pair just processed (vs_sim re-publishes frame 0 until it is
answered) is answered with the same estimate again, without another generation.

Bad input -- an unpaired or out-of-order image, a wrong encoding or size, a missing camera info, a
malformed joint state, a frame joint state that is missing or too old for MFF -- gives one throttled
log line per kind (``BadInput``); the image pair is skipped (or MFF is skipped for it and the estimate
says ``mff_applied = false``), the population is kept and the node keeps running.
"""

from __future__ import annotations

import threading
import time

import cv2
import numpy as np
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import CameraInfo, Image, JointState

from vs_interfaces import cdr
from vs_interfaces.contract import FRAME_CAMERA, FRAME_CAMERA_LEFT, FRAME_CAMERA_RIGHT, TOPICS, qos
from vs_interfaces.conversions import (
    camera_infos_to_rig,
    image_to_ndarray,
    joint_state_to_arrays,
    ndarray_to_image,
    ns_to_stamp,
    stamp_to_ns,
)
from vs_interfaces.msg import PoseEstimate
from vs_interfaces.plausibility import check_frame_id, check_nanosec, check_not_future, check_stamp_not_negative
from vs_interfaces.ros_main import NodeHealth, SuiteNode, TrustedClock, declare_parameters, run, wait_publishers_matched
from vs_interfaces.se3 import se3_to_quat_xyzw
from vs_interfaces.tf_ros import TfPublisher
from vs_interfaces.tf_tree import marker_estimate_transform

from . import mff as mff_core
from . import settings, viz
from .model import BALL_RGB, project_model
from .pairing import JointStateBuffer, LatestSlot, StereoPairer
from .params import SPECS
from .recogniser import BaselineRecogniser, Estimator, Recogniser

NODE_NAME = "vs_recognition"
STATS_PERIOD_S = 10.0  # wall-clock period of the progress log line
FRAME_IDS = {"left": FRAME_CAMERA_LEFT, "right": FRAME_CAMERA_RIGHT}


class RecognitionNode(SuiteNode):
    def __init__(self):
        super().__init__(NODE_NAME)
        values = declare_parameters(self, SPECS, settings.node_defaults())  # read-only: read once, here
        self.settings = s = settings.build(values)  # ValueError -> "refusing to start", exit code 2
        cv2.setNumThreads(s.opencv_threads)
        from vs_interfaces.kinematics import ArmKinematics

        # ʷT_C(q_k) for the target-motion filter (every estimator, every mff mode) and J_M for MFF
        self.kinematics = ArmKinematics()
        self.health = NodeHealth(self, self._health_counters)  # /diagnostics
        self.bad = self.health.bad
        self.clock = TrustedClock(self, self.bad)  # "now" from plausible /clocks only (kind ``clock``)
        self.dropped_frames = 0  # pairs skipped by the newest-wins hand-off (cumulative)
        self.processed = 0
        self.pairer = StereoPairer()
        self.joints = JointStateBuffer()
        self.slot = LatestSlot()
        self._infos: dict[str, tuple[bytes, int] | None] = {"left": None, "right": None}
        self._rig_cache: tuple[tuple[bytes, bytes], object] | None = None
        self._lock = threading.Lock()
        self.core: Estimator | None = None
        self._prev_stamp: int | None = None  # the last pair a generation ran on
        self._last_msg: bytes | None = None  # the last estimate published, serialized
        self._stats = {"processed": 0, "dropped": 0, "mff": 0, "time": 0.0, "since": time.monotonic()}
        self.repeats = 0  # re-sent pairs answered with the estimate already published
        self._matched_once = False  # the first-estimate wait for the publishers' matches (done once)

        self.pub_estimate = self.create_publisher(PoseEstimate, TOPICS.pose_estimate, qos("state"))
        self.pub_debug = (
            self.create_publisher(Image, TOPICS.recognition_debug, qos("sensor")) if s.debug_image else None
        )
        self.tf = TfPublisher(self) if values["tf"] else None
        self.pub_markers = None
        if values["markers"]:
            from visualization_msgs.msg import MarkerArray

            self.pub_markers = self.create_publisher(MarkerArray, TOPICS.recognition_markers, qos("state"))
        self.pub_debug_r = (
            self.create_publisher(Image, TOPICS.recognition_debug_right, qos("sensor"))
            if s.debug_image and values["markers"]
            else None
        )
        sensor = qos("sensor")
        # the images raw: read as views of the bytes they came in (vs_interfaces.cdr.image_view), never copied
        self.create_subscription(Image, TOPICS.left_image, lambda m: self._on_image("left", m), sensor, raw=True)
        self.create_subscription(Image, TOPICS.right_image, lambda m: self._on_image("right", m), sensor, raw=True)
        # the camera infos raw: deserialized (and the rig rebuilt) only when their content changes
        self.create_subscription(CameraInfo, TOPICS.left_info, lambda m: self._on_info("left", m), sensor, raw=True)
        self.create_subscription(CameraInfo, TOPICS.right_info, lambda m: self._on_info("right", m), sensor, raw=True)
        self.create_subscription(JointState, TOPICS.frame_joint_states, self._on_joint_state, sensor)

        self._running = True
        self._worker = threading.Thread(target=self._work, name="vs_recognition_ga", daemon=True)
        self._worker.start()
        self.get_logger().info(
            f"estimator {s.estimator}, ga_preset {s.ga_preset}, population {s.ga.population}, seed {s.ga.seed}, "
            f"first population {s.ga.initial_population}"
            f"{' round ' + str(list(s.ga.start_c_psi_m)) if s.ga.initial_population == 'start' else ''}, "
            f"mff {s.mff + (' (' + s.mff_velocity + ')' if s.mff != 'off' else '')}, "
            f"valid_threshold {s.valid_threshold}"
        )

    # --- callbacks: cheap, never run the GA -------------------------------------------------------------
    def _on_image(self, side: str, data: bytes) -> None:
        try:
            msg = cdr.image_view(data)
        except ValueError as exc:
            self.bad.reject("frame", f"{side} image dropped: {exc}")
            return
        stamp = stamp_to_ns(msg.header.stamp)
        try:
            check_frame_id(msg.header.frame_id, FRAME_IDS[side], f"{side} Image")
        except ValueError as exc:
            self.bad.reject("frame_id", f"{exc}; dropped")
            return
        try:
            check_stamp_not_negative(msg.header.stamp.sec, f"{side} Image")
            check_nanosec(msg.header.stamp.nanosec, f"{side} Image.header.stamp")
        except ValueError as exc:
            self.bad.reject("stamp", f"{exc}; dropped")
            return
        try:
            # pairing a far-future image would make every later image "out of order"
            check_not_future(stamp, self.clock.now_ns(), f"{side} image")
        except ValueError as exc:
            self.bad.reject("future_stamp", f"{exc}; dropped")
            return
        pair, rejects = self.pairer.add(side, stamp, msg)
        for r in rejects:
            self.bad.reject(r.kind, r.detail)
        if pair is not None:
            self.slot.put((pair, time.perf_counter()))

    def _on_info(self, side: str, data: bytes) -> None:
        try:
            r = cdr.Reader(data)
            r.stamp()
            frame_id = r.string()
        except (ValueError, IndexError) as exc:
            self.bad.reject("camera_info", f"{side} CameraInfo dropped: not a serialized CameraInfo ({exc})")
            return
        try:
            check_frame_id(frame_id, FRAME_IDS[side], f"{side} CameraInfo")
        except ValueError as exc:
            self.bad.reject("frame_id", f"{exc}; dropped")
            return
        with self._lock:
            self._infos[side] = (data, r.pos)  # (bytes, where the fields after the header start)

    def _on_joint_state(self, msg: JointState) -> None:
        try:
            a = joint_state_to_arrays(msg)
        except ValueError as exc:
            self.bad.reject("joint_state", f"{exc}; the frame joint state is ignored")
            self.joints.reject(stamp_to_ns(msg.header.stamp))  # its frame must not wait for it
            return
        self.joints.add(stamp_to_ns(msg.header.stamp), a["position"], a["velocity"])

    # --- the worker ---------------------------------------------------------------------------------------
    def _work(self) -> None:
        while self._running:
            got = self.slot.take(timeout=0.2)
            if got is None:
                continue
            (pair, t_arrival), dropped = got
            self.dropped_frames += dropped
            try:
                self._process(pair, t_arrival, dropped)
            except Exception as exc:  # noqa: BLE001 - a bug must not kill the node: count, log, report, go on
                if not self.context.ok():  # shutting down: publishing fails, that is no bug
                    break
                self.health.failures.failed(exc, f"processing the pair stamped {pair.stamp_ns} ns")
                self.health.publish_soon()

    def _rig(self):
        """The stereo rig the newest pair of camera infos defines (built again only when one of them changed)."""
        with self._lock:
            left, right = self._infos["left"], self._infos["right"]
        if left is None or right is None:
            missing = [k for k, v in (("left", left), ("right", right)) if v is None]
            raise ValueError(f"no {' and '.join(missing)} CameraInfo received yet")
        key = (left[0][left[1] :], right[0][right[1] :])  # everything but the stamps
        if self._rig_cache is None or self._rig_cache[0] != key:
            try:
                infos = [deserialize_message(d, CameraInfo) for d, _ in (left, right)]
            except Exception as exc:  # noqa: BLE001 - rclpy's deserializer raises its own errors on bad bytes
                raise ValueError(f"a CameraInfo does not deserialize: {exc}") from None
            self._rig_cache = (key, camera_infos_to_rig(*infos))
        return self._rig_cache[1]

    def _ensure_core(self, rig) -> None:
        s = self.settings
        if self.core is None:
            self.core = (
                Recogniser(
                    rig, s.ga, s.fitness, s.valid_threshold, mff_target=s.mff == "hand_target", target_config=s.target
                )
                if s.estimator == "ga"
                else BaselineRecogniser(rig, s.baseline, s.fitness, target_config=s.target)
            )
        else:
            self.core.set_rig(rig)

    def _motion(self, stamp: int) -> mff_core.Motion | None:
        s = self.settings
        if s.mff == "off" or s.estimator != "ga" or self._prev_stamp is None:
            return None
        wait = s.joint_state_wait
        prev = self.joints.at(self._prev_stamp, wait)
        cur = self.joints.at(stamp, wait) if s.mff_velocity == "mean" else None
        motion, why = mff_core.motion_between(
            self.kinematics, prev, cur, (stamp - self._prev_stamp) * 1e-9, s.mff_velocity, s.mff_max_dt
        )
        if motion is None:
            newest = self.joints.newest_ns()
            age = "none received" if newest is None else f"newest stamped {newest} ns"
            self.bad.reject(
                "mff_skipped", f"MFF skipped for the pair stamped {stamp} ns: {why} (frame joint states: {age})"
            )
        return motion

    def _process(self, pair, t_arrival: float, dropped: int) -> None:
        stamp = pair.stamp_ns
        if not self._matched_once:
            self._wait_matched(joining=stamp > 0)
        if stamp == self._prev_stamp and self._last_msg is not None:
            # the same frame sent again (vs_sim re-sends frame 0 until it is answered): the same answer,
            # not another generation
            self.pub_estimate.publish(self._last_msg)
            self.repeats += 1
            return
        try:
            rig = self._rig()
        except ValueError as exc:  # e.g. a distortion model the recogniser cannot use: one clear line per kind
            self.bad.reject("camera_info", f"stereo pair stamped {stamp} ns skipped: {exc}")
            return
        try:
            left = image_to_ndarray(pair.left)
            right = image_to_ndarray(pair.right)
            if left.shape != (rig.camera.height, rig.camera.width, 3) or right.shape != left.shape:
                raise ValueError(
                    f"images are {left.shape[1]}x{left.shape[0]} / {right.shape[1]}x{right.shape[0]}, "
                    f"the camera infos say {rig.camera.width}x{rig.camera.height}"
                )
        except ValueError as exc:
            self.bad.reject("frame", f"stereo pair stamped {stamp} ns skipped: {exc}")
            return
        self._ensure_core(rig)
        with self.core_time:
            motion = self._motion(stamp)
        # wait for this frame's joint state only when the stream exists (tests that send bare images don't pay)
        current = self.joints.at(stamp, self.settings.joint_state_wait if self.joints.newest_ns() is not None else 0.0)
        with self.core_time:
            w_T_c = None if current is None else self.kinematics.w_T_c(current.q)  # ʷT_C(q_k) of this frame
        if current is None:
            self.bad.reject(
                "target_no_joint_state",
                f"no frame joint state stamped {stamp} ns: the pair's "
                f"estimate does not update the target-motion filter",
            )
        with self.core_time:
            est = self.core.step(left, right, motion, stamp_s=stamp * 1e-9, w_T_c=w_T_c)
        self._prev_stamp = stamp
        if est.lens_warning:  # the GA checks the CameraInfo's D against the images
            self.bad.reject("camera_info_distortion", est.lens_warning)

        header = ns_to_stamp(stamp)
        p, q = se3_to_quat_xyzw(est.c_T_m)
        if not (np.all(np.isfinite(p)) and np.all(np.isfinite(q))):
            raise ValueError(f"the estimate for the pair stamped {stamp} ns is not finite")
        tw = est.target
        twist = np.zeros(6) if tw is None else np.concatenate((tw.linear, tw.angular)).astype(float)
        covariance = np.zeros(36) if tw is None else np.asarray(tw.covariance, float).reshape(-1)
        processing = time.perf_counter() - t_arrival
        data = cdr.pose_estimate(  # the message's bytes, written directly (vs_interfaces.cdr)
            header.sec,
            header.nanosec,
            FRAME_CAMERA,
            p,
            q,
            fitness=float(est.fitness),
            generation=int(est.generation),
            valid=bool(est.valid),
            mff_applied=bool(est.mff_applied),
            processing_time=processing,
            dropped_frames=int(dropped),
            estimator=est.estimator,
            target_twist_valid=tw is not None and bool(tw.converged),
            target_twist=twist,
            target_twist_covariance=covariance,
            mff_target_applied=bool(est.mff_target_applied),
        )
        self.pub_estimate.publish(data)  # first: the servo (and in lockstep the whole loop) waits for it
        if self.tf is not None:  # camera -> marker_estimate, stamped like the estimate
            self.tf.send([marker_estimate_transform(est.c_T_m)], header)
        self._last_msg = data
        if self.pub_debug is not None:
            self.pub_debug.publish(self._debug_image(left, rig, est, ns_to_stamp(stamp)))
        if self.pub_debug_r is not None:
            self.pub_debug_r.publish(self._debug_image(right, rig, est, ns_to_stamp(stamp), side="right"))
        if self.pub_markers is not None and isinstance(self.core, Recogniser):
            self.pub_markers.publish(marker_array_bytes(viz.recogniser_scene(self.core, est), header))
        self._log_stats(est, bool(est.mff_applied), processing, dropped)

    def _wait_matched(self, joining: bool) -> None:
        """Before the first estimate: its publishers must have matched every subscriber in the graph (and, when
        the node joins a running graph, for ``publish_match_settle`` with no new subscriber appearing)."""
        self._matched_once = True
        pubs = [self.pub_estimate] + [p for p in (self.pub_markers,) if p is not None]
        if self.tf is not None:
            pubs.append(self.tf.publisher)
        t0 = time.monotonic()
        settle = self.settings.publish_match_settle if joining else 0.0
        short = wait_publishers_matched(
            self,
            pubs,
            self.settings.publish_match_timeout,
            settle=settle,
            subscriber_nodes=self.settings.publish_match_wait_for_nodes,
        )
        if short:
            self.get_logger().warning(
                f"publishing the first estimate although the publishers have not matched every subscriber within "
                f"publish_match_timeout {self.settings.publish_match_timeout:g} s (topic: (matched, shown), or a "
                f"node of publish_match_wait_for_nodes not seen subscribing): {short}"
            )
        elif time.monotonic() - t0 > 0.05:
            self.get_logger().info(f"publishers matched every subscriber after {time.monotonic() - t0:.2f} s")

    def _debug_image(self, left: np.ndarray, rig, est, stamp, side: str = "left") -> Image:
        img = np.ascontiguousarray(left.copy())
        proj = project_model(est.psi[None], rig)
        cam = 0 if side == "left" else 1
        for k in range(3):
            centre = (int(round(proj.u[cam, 0, k])), int(round(proj.v[cam, 0, k])))
            radius = max(1, int(round(proj.ru[0, k])))
            colour = tuple(int(c) for c in (255 - BALL_RGB[k]))  # the complementary colour stands out
            cv2.circle(img, centre, radius, colour, 1, cv2.LINE_AA)
        cv2.putText(
            img,
            f"F={est.fitness:.3f} {'valid' if est.valid else 'invalid'}",
            (4, 14),
            cv2.FONT_HERSHEY_SIMPLEX,
            0.4,
            (0, 0, 0),
            1,
            cv2.LINE_AA,
        )
        return ndarray_to_image(img, stamp, FRAME_CAMERA_LEFT if side == "left" else FRAME_CAMERA_RIGHT)

    def _health_counters(self) -> dict[str, int]:
        return {"dropped_frames": self.dropped_frames, "pairs_processed": self.processed, "repeats": self.repeats}

    def _log_stats(self, est, mff_applied: bool, processing_time: float, dropped: int) -> None:
        self.processed += 1
        st = self._stats
        st["processed"] += 1
        st["dropped"] += dropped
        st["mff"] += int(mff_applied)
        st["time"] += processing_time
        now = time.monotonic()
        if now - st["since"] >= STATS_PERIOD_S:
            n = st["processed"]
            self.get_logger().info(
                f"{n} pairs in {now - st['since']:.1f} s, {st['dropped']} dropped, MFF on {st['mff']}, "
                f"mean processing {st['time'] / n * 1e3:.2f} ms, last F {est.fitness:.3f} "
                f"({'valid' if est.valid else 'invalid'}), re-sent pairs {self.repeats}, "
                f"rejected inputs {dict(self.bad.counts)}"
            )
            self._stats = {"processed": 0, "dropped": 0, "mff": 0, "time": 0.0, "since": now}

    def close(self) -> None:
        self._running = False
        self.slot.close()
        self._worker.join(timeout=2.0)


def marker_array_bytes(sc: viz.Scene, stamp) -> bytes:
    """The serialized visualization_msgs/MarkerArray of a ``viz.Scene`` in frame camera (namespaces: model,
    population, elite, mff_prediction; a frame without MFF deletes the prediction), written directly
    (``vs_interfaces.cdr``: rclpy's conversion of a hundred Points costs more than sending them)."""
    from visualization_msgs.msg import Marker

    sec, nanosec = int(stamp.sec), int(stamp.nanosec)
    out = cdr.Writer()
    out.u32(4)
    ball = 2 * viz.MARKER_BALL_RADIUS
    cam = FRAME_CAMERA
    cdr.marker(out, sec, nanosec, cam, "model", 0, Marker.SPHERE_LIST, Marker.ADD, scale=ball, rgba=(1, 1, 1, 1),
               points=sc.balls, colours=viz.BALL_RGBA)  # fmt: skip
    cdr.marker(out, sec, nanosec, cam, "population", 0, Marker.POINTS, Marker.ADD, scale=0.008, rgba=(1, 1, 1, 1),
               points=sc.population, colours=sc.population_rgba)  # fmt: skip
    cdr.marker(out, sec, nanosec, cam, "elite", 0, Marker.SPHERE_LIST, Marker.ADD, scale=0.025,
               rgba=(1.0, 0.85, 0.0, 1.0), points=np.asarray(sc.elite)[None])  # fmt: skip
    if sc.prediction is not None:
        cdr.marker(out, sec, nanosec, cam, "mff_prediction", 0, Marker.SPHERE_LIST, Marker.ADD, scale=ball,
                   rgba=(1, 1, 1, 0.35), points=sc.prediction)  # fmt: skip
    else:
        cdr.marker(out, sec, nanosec, cam, "mff_prediction", 0, Marker.ARROW, Marker.DELETE)
    return out.bytes()


def main(args=None) -> int:
    return run(RecognitionNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
