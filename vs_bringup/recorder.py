"""``vs-record``: record topics of the graph to one MCAP file (ROS 2 profile), like ``ros2 bag record``.

Messages are taken as serialized CDR (``raw=True``) and written unchanged with their receive time as
MCAP ``log_time`` and the publisher's source timestamp as ``publish_time``. Schemas carry the full
``ros2msg`` definitions (the suite's own types too), chunks are zstd-compressed and written out by size
and every ``flush_interval`` seconds, so memory stays bounded and a hard kill keeps every flushed chunk.
SIGINT/SIGTERM close the file properly (summary and footer).

Parameters: ``output`` (path, required), ``topics`` (list; empty = every topic of the suite's contract),
``images`` (``off`` | ``every_n`` | ``all``), ``image_every_n``, ``flush_interval`` [s], ``chunk_size``
[bytes], ``metadata_json`` (a JSON object written as the MCAP metadata record ``run``).

What it has matched: ``MATCHED_TOPIC`` (std_msgs/String, JSON ``{"matched": {topic: publishers},
"matched_total": {topic: publishers ever matched}}``, transient local) is published whenever one of those
numbers changes. ``vs-run`` releases a lockstep sim only once every publisher the graph shows on a recorded
topic is matched, so that a recording holds every message from frame 0; when it respawns a node, it holds
the sim until ``matched_total`` has grown on each topic the node published (the dead node's publishers
stay matched until their DDS lease ends, so the current count cannot tell).

What it lost: each message carries its publisher's sequence number (DDS numbers a writer's samples
1, 2, 3 ...). Per topic the recorder counts the samples it never received: those before the first one it
got (published before it matched the publisher) and the gaps between (a reader queue that overflowed, a
best-effort sample lost). A topic whose numbers start again while the recorder has matched a new publisher
has a new publisher (a respawned node, counted even while the dead one's match lingers); a topic with several
live publishers at once (``/diagnostics``: every node) is not counted, since a sample does not say whose
number it carries (``loss_count.SequenceLossCounter``, the pure core). The counts are written to the MCAP
metadata record ``lost`` at close (``{topic: {"before_first": n, "gaps": n}}`` as JSON strings per topic, only
topics that lost something, plus ``total`` and ``not_counted``, the topics left out) and logged.

When the OS refuses a write (a full disk, an I/O error) it stops: one error line (``stopped recording: ...``), no
more writes, the file closed as it is (readable up to its last complete chunk; no summary, no ``lost`` record)
and exit status ``WRITE_FAILED_EXIT``, which vs-run names.
"""

from __future__ import annotations

import errno
import json
import platform
import time
from importlib import metadata as importlib_metadata

from rcl_interfaces.msg import ParameterDescriptor
from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import String

from vs_interfaces.contract import IMAGE_TOPICS, LATCHED_TOPICS, TOPIC_TYPES
from vs_interfaces.heap import return_large_blocks_to_the_os
from vs_interfaces.mcap_core import McapSink
from vs_interfaces.ros_main import SuiteNode, run

from .loss_count import SequenceLossCounter
from .msgtypes import get_message

QOS_YAML = (
    "- history: 1\n  depth: 500\n  reliability: 1\n  durability: 2\n  deadline: {sec: 0, nsec: 0}\n"
    "  lifespan: {sec: 0, nsec: 0}\n  liveliness: 1\n  liveliness_lease_duration: {sec: 0, nsec: 0}\n"
    "  avoid_ros_namespace_conventions: false\n"
)
#: Latched topics (/tf_static, /robot_description): offered transient local (durability 1), depth 1, so that a
#: player republishes them latched, as rosbag2 records them.
QOS_YAML_LATCHED = QOS_YAML.replace("depth: 500", "depth: 1").replace("durability: 2", "durability: 1")

#: where the recorder says which publishers it has matched (read by vs-run's lockstep start gate)
MATCHED_TOPIC = "/vs_record/matched"
MATCHED_BACKUP_PERIOD_S = 0.25  # the report is re-checked this often besides each match event

#: the recorder's exit status when the OS refused a write (vs-run: "could not write the recording")
WRITE_FAILED_EXIT = 3

PACKAGES = ("vs-suite", "ros-jazzy-rclpy", "pybullet", "pin", "numpy", "opencv-python-headless", "mcap")


def package_versions() -> dict[str, str]:
    out = {}
    for p in PACKAGES:
        try:
            out[p] = importlib_metadata.version(p)
        except importlib_metadata.PackageNotFoundError:
            out[p] = "not installed"
    out["python"] = platform.python_version()
    return out


def _reliable(depth: int, durability) -> QoSProfile:
    """A reliable keep-last QoS of ``depth`` and ``durability``."""
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST, depth=depth, reliability=ReliabilityPolicy.RELIABLE, durability=durability
    )


class RecorderNode(SuiteNode):
    def __init__(self):
        super().__init__("vs_record")
        d = self.declare_parameter
        output = d("output", "", ParameterDescriptor(description="MCAP file to write (required)")).value
        topics = d("topics", [""], ParameterDescriptor(description="topics to record; empty = all suite topics")).value
        self._images = d("images", "all", ParameterDescriptor(description="all (default) | every_n | off")).value
        self._every_n = d("image_every_n", 10, ParameterDescriptor(description="keep every Nth image")).value
        flush = d("flush_interval", 1.0, ParameterDescriptor(description="seconds between forced chunk flushes")).value
        chunk = d("chunk_size", 4 * 1024 * 1024, ParameterDescriptor(description="MCAP chunk size [bytes]")).value
        meta = d("metadata_json", "{}", ParameterDescriptor(description="run metadata (JSON object)")).value
        if not output:
            raise ValueError("parameter 'output' (the MCAP file to write) is required")
        if self._images not in ("off", "every_n", "all"):
            raise ValueError(f"parameter 'images' must be off, every_n or all, got {self._images!r}")
        if self._every_n < 1 or flush <= 0 or chunk < 1024:
            raise ValueError("image_every_n must be >= 1, flush_interval > 0, chunk_size >= 1024")
        try:
            run_meta = json.loads(meta)
            if not isinstance(run_meta, dict):
                raise ValueError
        except ValueError:
            raise ValueError(f"parameter 'metadata_json' must be a JSON object, got {meta[:80]!r}") from None
        wanted = [t for t in topics if t] or sorted(TOPIC_TYPES)
        if self._images == "off":
            wanted = [t for t in wanted if t not in IMAGE_TOPICS]
        self._sink = McapSink(output, chunk_size=int(chunk), flush_interval=float(flush))
        self.exit_code = 0  # WRITE_FAILED_EXIT once a write failed (ros_main.run exits with it)
        self._sink.add_metadata("run", {k: v if isinstance(v, str) else json.dumps(v) for k, v in run_meta.items()})
        self._sink.add_metadata("versions", package_versions())
        self._pending = set(wanted)
        self._counts: dict[str, int] = {}
        self._subs: dict[str, object] = {}
        self._loss: dict[str, SequenceLossCounter] = {}  # per topic, from the samples' DDS sequence numbers
        self._matched_sent: tuple | None = None
        self._matched_total: dict[str, int] = {}  # publishers each subscription has ever matched, by topic
        self._pub_matched = self.create_publisher(String, MATCHED_TOPIC, _reliable(1, DurabilityPolicy.TRANSIENT_LOCAL))
        # deep reader queues: nothing is dropped on the reader side while the recorder is busy (start-up,
        # a chunk being compressed); image queues are kept shorter to bound memory. Latched topics: transient
        # local, so the message published before the recorder matched is still delivered once, at the start of
        # the file (as rosbag2 records transient-local topics); one per publisher.
        self._qos = _reliable(500, DurabilityPolicy.VOLATILE)
        self._image_qos = _reliable(60, DurabilityPolicy.VOLATILE)
        self._latched_qos = _reliable(10, DurabilityPolicy.TRANSIENT_LOCAL)
        for t in list(self._pending):
            if t in TOPIC_TYPES:
                self._subscribe(t, TOPIC_TYPES[t])
        # topics not seen yet: looked for in the graph until every one is subscribed
        self._discover_timer = self.create_timer(0.5, self._discover) if self._pending else None
        # the matched report goes out on each match event; this timer only backs it up
        self._matched_timer = self.create_timer(MATCHED_BACKUP_PERIOD_S, self._report_matched)
        self._stats_timer = self.create_timer(5.0, self._log_stats)
        self._t0 = time.monotonic()
        self.get_logger().info(f"recording {len(wanted)} topics to {output} (images: {self._images})")

    def _subscribe(self, topic: str, type_name: str) -> None:
        cls = get_message(type_name)
        latched = topic in LATCHED_TOPICS
        self._sink.add_channel(topic, type_name, QOS_YAML_LATCHED if latched else QOS_YAML)
        self._counts[topic] = 0
        self._loss[topic] = SequenceLossCounter()
        image = topic in IMAGE_TOPICS

        def cb(data, info, topic=topic, image=image):
            n = self._counts[topic]
            self._counts[topic] = n + 1
            self._loss[topic].sample(info.get("publication_sequence_number"), self._matched_total.get(topic, 0))
            if image and self._images == "every_n" and n % self._every_n:
                return
            if self._sink.failed is not None:
                return
            try:
                with self.core_time:
                    self._sink.write(topic, data, info["received_timestamp"], info["source_timestamp"])
            except OSError as exc:
                self._stop_recording(exc)

        qos = self._latched_qos if latched else self._image_qos if image else self._qos

        def on_matched(info, topic=topic):
            # cumulative: a respawned node's new publisher raises it even while the dead one's is still matched
            self._matched_total[topic] = int(info.total_count)
            self._report_matched()

        self._subs[topic] = self.create_subscription(
            cls, topic, cb, qos, raw=True, event_callbacks=SubscriptionEventCallbacks(matched=on_matched)
        )
        self._pending.discard(topic)

    def _stop_recording(self, exc: OSError) -> None:
        """A write failed: say so once, and stop the node (``run`` exits with ``WRITE_FAILED_EXIT``)."""
        code = errno.errorcode.get(exc.errno or 0, str(exc.errno))
        self.get_logger().error(
            f"stopped recording: cannot write {self._sink.path}: {exc.strerror or exc} ({code}); "
            f"{self._sink.messages} messages taken, the file is readable up to its last complete chunk"
        )
        self.exit_code = WRITE_FAILED_EXIT
        self.context.try_shutdown()

    def matched(self) -> dict[str, int]:
        """Publishers each subscription has matched (reader side), by topic."""
        return {t: sub.get_publisher_count() for t, sub in sorted(self._subs.items())}

    def lost(self) -> dict[str, dict[str, int]]:
        return {t: {"before_first": c.before_first, "gaps": c.gaps} for t, c in sorted(self._loss.items()) if c.lost}

    def not_counted(self) -> list[str]:
        """Topics with several live publishers at once: their losses cannot be counted."""
        return sorted(t for t, c in self._loss.items() if c.multi)

    def _report_matched(self) -> None:
        m, total = self.matched(), dict(sorted(self._matched_total.items()))
        if (m, total) != self._matched_sent:
            self._matched_sent = (m, total)
            report = {"matched": m, "matched_total": total, "pending": sorted(self._pending)}
            self._pub_matched.publish(String(data=json.dumps(report)))

    def _discover(self) -> None:
        for name, types in self.get_topic_names_and_types():
            if name in self._pending and types:
                self._subscribe(name, types[0])
        if not self._pending and self._discover_timer is not None:
            self.destroy_timer(self._discover_timer)
            self._discover_timer = None

    def _log_stats(self) -> None:
        el = time.monotonic() - self._t0
        self.get_logger().info(
            f"{self._sink.messages} messages, {self._sink.bytes / 1e6:.1f} MB in {el:.0f} s"
            + (f"; not yet seen: {sorted(self._pending)}" if self._pending else "")
        )

    def close(self) -> None:
        if self._sink.failed is None:
            try:
                self._finish()
            except OSError as exc:
                self._stop_recording(exc)
        self._sink.close()
        self.get_logger().info(f"closed {self._sink.path}: {self._sink.messages} messages")

    def _finish(self) -> None:
        """The closing records (``received_counts``, ``lost``) and the file's summary and footer."""
        self._sink.add_metadata("received_counts", {k: str(v) for k, v in self._counts.items()})
        lost = self.lost()
        total = sum(v["before_first"] + v["gaps"] for v in lost.values())
        self._sink.add_metadata(
            "lost",
            {
                **{t: json.dumps(v) for t, v in lost.items()},
                "total": str(total),
                "not_counted": json.dumps(self.not_counted()),
            },
        )
        if total:
            self.get_logger().warning(f"lost {total} messages (never received; by topic: {lost})")
        self._sink.close()


def main(args=None) -> int:
    return_large_blocks_to_the_os()
    # Wall-clock node (like rosbag2 without --use-sim-time): its timers must run without /clock.
    return run(RecorderNode, args, sim_time=False)


if __name__ == "__main__":
    raise SystemExit(main())
