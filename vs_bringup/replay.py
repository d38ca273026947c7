"""``vs-replay``: offline re-recognition. What would a changed recogniser have seen in a recorded run?

    vs-replay RUN.mcap [--out DIR] [--set nodes.recognition.params.population=200 ...] [--images off|all]
                       [--frame-timeout S] [--quiet]

It starts a fresh vs-recognition (its own process, in its own ROS graph: a leased ROS_DOMAIN_ID, as vs-run does)
with the parameters the recorded run gave it (the recording's ``run`` metadata), changed by the ``--set`` items
(vs-run's keys: ``nodes.<recogniser>.params.<name>=<value>``, or ``mff``, ``seed``, ``start_c_psi_m``), and a recorder
(vs-record) writing ``DIR/replay.mcap``. Then it plays the recording into it in lockstep (``replay_core.plan``): for
each recorded frame, /clock at the frame stamp, the frame's ground truth and servo goal, its frame joint state, both
camera infos and both images, and it waits until vs-recognition has published its pose estimate for that stamp before
the next frame: one generation per recorded frame, however slow the machine. At the end it analyses both recordings
with ``vs_analysis`` and prints the figures side by side (F̄, recognition error, invalid fraction) and whether the
estimates are identical to the recorded ones (message by message, wall-clock fields blanked:
``vs_analysis.compare``); ``DIR/replay_figures.json`` holds the same, with both runs' whole figures.

Exit codes: 0 done, 1 vs-recognition or the recorder died or did not answer a frame, 2 a recording that cannot be
replayed or a bad ``--set``, 130 interrupted.
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import sys
import time
from datetime import datetime
from pathlib import Path

from vs_interfaces.contract import IMAGE_TOPICS, TOPICS
from vs_interfaces.runtime import prepare_environment

from . import scenario as sc
from .graph import NodeProcess, ProcessGraph
from .interrupt import StopRequest
from .replay_core import (
    RECOGNISER,
    ReplayError,
    ReplayParams,
    Schedule,
    format_table,
    frames,
    is_evaluation,
    plan,
    recogniser_params,
    replay_metadata,
    side_by_side,
)

RECOGNISER_NODE = sc.EXECUTABLES[RECOGNISER]  # vs-recognition's node name
READY_TIMEOUT_S = 60.0
MATCH_TIMEOUT_S = 60.0
PLAY_DEPTH = 50  # the player's publishers keep this many samples (one frame is in flight at a time)


class ReplayFailed(RuntimeError):
    def __init__(self, node: str, message: str, log: Path | None):
        super().__init__(message)
        self.node, self.log = node, log


class Player:
    """vs-replay's rclpy node in the replay's graph: a publisher per played topic, the estimates it waits for."""

    def __init__(self, graph: ProcessGraph, types: dict[str, str], stop: StopRequest):
        import rclpy
        from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
        from rclpy.signals import SignalHandlerOptions

        from vs_interfaces.msg import PoseEstimate
        from vs_interfaces.ros_main import SuiteNode, make_executor

        from .msgtypes import get_message

        for k in ("ROS_AUTOMATIC_DISCOVERY_RANGE", "FASTRTPS_DEFAULT_PROFILES_FILE", "ROS_LOG_DIR"):
            if k in graph.env:
                os.environ[k] = graph.env[k]
        self._rclpy = rclpy
        self.stop = stop
        self.context = rclpy.Context()
        rclpy.init(context=self.context, domain_id=graph.domain_id, signal_handler_options=SignalHandlerOptions.NO)
        self.node = SuiteNode("vs_replay", context=self.context)
        self.executor = make_executor(context=self.context)
        self.executor.add_node(self.node)
        qos = QoSProfile(
            history=HistoryPolicy.KEEP_LAST,
            depth=PLAY_DEPTH,
            reliability=ReliabilityPolicy.RELIABLE,
            durability=DurabilityPolicy.VOLATILE,
        )
        self.pubs = {t: self.node.create_publisher(get_message(n), t, qos) for t, n in sorted(types.items())}
        self.answered: set[int] = set()  # stamps [ns] of the estimates received
        self.node.create_subscription(PoseEstimate, TOPICS.pose_estimate, self._on_estimate, qos, raw=True)

    def _on_estimate(self, data: bytes) -> None:
        from vs_interfaces import cdr

        sec, nanosec = cdr.Reader(data).stamp()
        self.answered.add(sec * 1_000_000_000 + nanosec)

    def spin(self, seconds: float) -> None:
        end = time.monotonic() + seconds
        while True:
            self.stop.check()
            self.executor.spin_once(timeout_sec=max(0.0, min(0.05, end - time.monotonic())))
            if time.monotonic() >= end:
                break

    def node_names(self) -> set[str]:
        return {n for n, _ns in self.node.get_node_names_and_namespaces()}

    def wait_matched(self, subscribers: dict[str, tuple[str, ...]]) -> dict[str, object]:
        """Until every publisher has matched every subscription the graph shows and the nodes ``subscribers`` names
        for its topic are seen subscribing to it, and vs-recognition's estimates reach this node (what is still
        missing after ``MATCH_TIMEOUT_S``; empty: all matched)."""
        from vs_interfaces.ros_main import wait_publishers_matched

        short: dict[str, object] = {}
        for nodes in sorted(set(subscribers.values())):
            pubs = [p for t, p in self.pubs.items() if subscribers.get(t) == nodes]
            short.update(wait_publishers_matched(self.node, pubs, MATCH_TIMEOUT_S, subscriber_nodes=nodes))
        end = time.monotonic() + MATCH_TIMEOUT_S
        while self.node.count_publishers(TOPICS.pose_estimate) == 0 and time.monotonic() < end:
            self.spin(0.05)
        if self.node.count_publishers(TOPICS.pose_estimate) == 0:
            short[TOPICS.pose_estimate] = "no publisher seen"
        return short

    def play(self, messages: list[tuple[str, bytes]]) -> None:
        for topic, data in messages:
            self.pubs[topic].publish(data)

    def wait_answer(self, stamp_ns: int, timeout: float, recogniser: NodeProcess, recorder: NodeProcess) -> None:
        end = time.monotonic() + timeout
        while stamp_ns not in self.answered:
            for proc in (recogniser, recorder):
                if not proc.alive():
                    raise ReplayFailed(proc.name, f"{proc.name} exited with code {proc.returncode}", proc.log_path)
            if time.monotonic() > end:
                raise ReplayFailed(
                    recogniser.name,
                    f"no pose estimate for the frame stamped {stamp_ns * 1e-9:.4f} s within {timeout:g} s "
                    f"(--frame-timeout): vs-recognition skipped the frame (see its log) or hung",
                    recogniser.log_path,
                )
            self.stop.check()
            self.executor.spin_once(timeout_sec=0.05)

    def all_acked(self, timeout: float) -> list[str]:
        """Wait until every matched subscriber has acknowledged every sample; the topics where one has not."""
        from rclpy.duration import Duration

        end = time.monotonic() + timeout
        return [
            t
            for t, p in self.pubs.items()
            if not p.wait_for_all_acked(Duration(nanoseconds=int(max(0.0, end - time.monotonic()) * 1e9)))
        ]

    def close(self) -> None:
        self.executor.shutdown(timeout_sec=1.0)
        self.node.destroy_node()
        self._rclpy.try_shutdown(context=self.context)


class Replay:
    def __init__(
        self,
        schedule: Schedule,
        rp: ReplayParams,
        out: Path,
        *,
        sets: list[str],
        images: str = "off",
        frame_timeout: float = 60.0,
        quiet: bool = False,
        argv: list[str] | None = None,
    ):
        self.schedule, self.rp, self.out, self.sets = schedule, rp, out, sets
        self.images, self.frame_timeout, self.quiet = images, frame_timeout, quiet
        self.argv = argv or []
        self.mcap = out / "replay.mcap"
        self.stop_request = StopRequest()
        self.played = 0

    def say(self, text: str) -> None:
        if not self.quiet:
            print(f"[vs-replay] {text}", flush=True)

    def wait_ready(self, player: Player, proc: NodeProcess, node_name: str) -> None:
        end = time.monotonic() + READY_TIMEOUT_S
        while node_name not in player.node_names():
            if not proc.alive():
                raise ReplayFailed(
                    proc.name, f"{proc.name} exited with code {proc.returncode} while starting", proc.log_path
                )
            if time.monotonic() > end:
                raise ReplayFailed(
                    proc.name, f"{proc.name} did not come up within {READY_TIMEOUT_S:g} s", proc.log_path
                )
            player.spin(0.1)

    def subscribers(self) -> dict[str, tuple[str, ...]]:
        """The nodes that subscribe to each played topic: the recorder (to the images only with ``--images all``),
        vs-recognition to its inputs (not to the evaluation topics)."""
        out = {}
        for topic in self.schedule.types:
            recorded = self.images == "all" or topic not in IMAGE_TOPICS
            nodes = ((sc.RECORDER_NODE,) if recorded else ()) + (() if is_evaluation(topic) else (RECOGNISER_NODE,))
            out[topic] = nodes
        return out

    def metadata(self) -> dict[str, str]:
        meta = replay_metadata(self.schedule.metadata.get("run", {}), self.rp, self.schedule.path, self.sets)
        meta["command"] = " ".join(self.argv)
        meta["started_utc"] = datetime.now().astimezone().isoformat(timespec="seconds")
        return meta

    def play_all(self, player: Player, graph: ProcessGraph) -> None:
        recogniser, recorder = graph.nodes["recognition"], graph.nodes["recorder"]
        n = len(self.schedule.frames)
        every = max(1, n // 10)
        t0 = time.monotonic()
        for k, frame in enumerate(frames(self.schedule)):
            player.play(frame.messages)
            player.wait_answer(frame.stamp_ns, self.frame_timeout, recogniser, recorder)
            self.played = k + 1
            if (k + 1) % every == 0 or k + 1 == n:
                self.say(f"frame {k + 1}/{n} (t = {frame.stamp_ns * 1e-9:.3f} s), {time.monotonic() - t0:.1f} s wall")

    def execute(self) -> int:
        self.out.mkdir(parents=True, exist_ok=True)
        graph = ProcessGraph(self.out)
        self.say(
            f"replaying {len(self.schedule.frames)} frames of {self.schedule.path} into a fresh vs-recognition "
            f"on ROS_DOMAIN_ID={graph.domain_id}"
            + (f" with {', '.join(f'{k}={v!r}' for k, v in self.rp.overrides.items())}" if self.rp.overrides else "")
        )
        for w in self.schedule.warnings:
            self.say(f"warning: {w}")
        code, failure, player = 0, None, None
        self.stop_request.armed = True
        try:
            player = Player(graph, self.schedule.types, self.stop_request)
            recorder = graph.start_node(
                "vs-record",
                {
                    "output": str(self.mcap),
                    "topics": [""],
                    "images": self.images,
                    "metadata_json": json.dumps(self.metadata()),
                },
                name="recorder",
            )
            self.wait_ready(player, recorder, sc.RECORDER_NODE)
            recogniser = graph.start_node(RECOGNISER, self.rp.params, name="recognition")
            self.wait_ready(player, recogniser, RECOGNISER_NODE)
            short = player.wait_matched(self.subscribers())
            if short:
                self.say(f"warning: not every subscriber matched within {MATCH_TIMEOUT_S:g} s: {short}; playing anyway")
            self.play_all(player, graph)
            unacked = player.all_acked(30.0)
            if unacked:
                self.say(f"warning: not every sample acknowledged within 30 s on {unacked}")
            player.spin(1.0)  # the recorder takes the last estimate
        except ReplayFailed as exc:
            failure, code = exc, 1
        except KeyboardInterrupt:
            self.say("interrupted: stopping the graph")
            code = 130
        finally:
            codes = {}  # the recogniser first, then the recorder (it takes what the recogniser sent)
            if "recognition" in graph.nodes:
                codes["recognition"] = graph.nodes["recognition"].stop(grace=10.0)
            if "recorder" in graph.nodes:
                if player is not None and not self.stop_request.requested:
                    player.spin(0.5)
                codes["recorder"] = graph.nodes["recorder"].stop(grace=20.0)
            if player is not None:
                player.close()
            graph.close()
            self.stop_request.armed = False
        if failure is not None:
            log = f"; see its log: {failure.log}" if failure.log else ""
            print(f"[vs-replay] FAILED after {self.played} frames: {failure}{log}", file=sys.stderr, flush=True)
        bad = {n: c for n, c in codes.items() if c not in (0, None, -signal.SIGINT)}
        if bad and code == 0:
            self.say(f"warning: nodes exited with non-zero codes at stop: {bad}")
        self.say(f"logs: {graph.log_dir}")
        if code == 0 and self.mcap.exists():
            self.say(f"MCAP: {self.mcap} ({self.mcap.stat().st_size / 1e6:.1f} MB)")
            self.analyze()
        return code

    def analyze(self) -> dict:
        """Both recordings' figures side by side, the estimates compared; printed and written to
        ``replay_figures.json``."""
        from vs_analysis import compute_figures, load_recording
        from vs_analysis.compare import compare, content
        from vs_interfaces.provenance import write_result

        original = compute_figures(load_recording(self.schedule.path))
        replay = compute_figures(load_recording(self.mcap))
        rows = side_by_side(original, replay)
        topic = {TOPICS.pose_estimate}
        cmp = compare(content(self.schedule.path, topic), content(self.mcap, topic)).get(TOPICS.pose_estimate, {})
        identical = bool(cmp.get("common")) and cmp.get("differ") == 0
        for line in format_table(rows).splitlines():
            self.say(line)
        if cmp:
            self.say(
                f"estimates: {'identical to the recorded ones' if identical else 'DIFFER from the recorded ones'} on "
                f"{cmp['common']} common frames (recorded {cmp['frames_a']}, replayed {cmp['frames_b']}"
                + (
                    f"; {cmp['differ']} differ, the first at {cmp['first_difference_s']:.4f} s)"
                    if cmp["differ"]
                    else ")"
                )
            )
        for w in replay["warnings"]:
            self.say(f"warning (replay.mcap): {w}")
        doc = {
            "recording": str(self.schedule.path),
            "replay": str(self.mcap),
            "sets": self.sets,
            "overrides": self.rp.overrides,
            "recogniser_params": self.rp.params,
            "frames_played": self.played,
            "side_by_side": rows,
            "estimates_compared": cmp,
            "estimates_identical": identical,
            "original": original,
            "replayed": replay,
        }
        path = write_result(self.out / "replay_figures.json", doc, command=self.argv)
        self.say(f"figures: {path}")
        return doc


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="vs-replay", description=__doc__.split("\n\n")[0].replace("``", ""))
    ap.add_argument("recording", type=Path, help="a run's MCAP (vs-run's run.mcap, recorded with images)")
    ap.add_argument("--out", type=Path, help="output directory (default: replay-<time> next to the recording)")
    ap.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="change the recogniser's parameters as vs-run's --set does: nodes.<recogniser>.params.<name>=<value>, "
        "or mff / seed / start_c_psi_m (checked against vs-recognition's table before anything starts)",
    )
    ap.add_argument(
        "--images",
        choices=("off", "all"),
        default="off",
        help="record the played images into replay.mcap too (default off: the original recording holds them)",
    )
    ap.add_argument(
        "--frame-timeout",
        type=float,
        default=60.0,
        metavar="S",
        help="wall seconds to wait for the estimate of one frame before giving up (default 60)",
    )
    ap.add_argument("--quiet", action="store_true")
    return ap


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    a = build_parser().parse_args(argv)
    if not a.frame_timeout > 0:
        print("vs-replay: --frame-timeout must be > 0", file=sys.stderr)
        return 2
    try:
        schedule = plan(a.recording)
        rp = recogniser_params(schedule.run_info, a.set, str(a.recording))
    except ReplayError as exc:
        print(f"vs-replay: {exc}", file=sys.stderr)
        return 2
    out = a.out or a.recording.parent / f"replay-{datetime.now().strftime('%Y%m%d-%H%M%S')}"
    prepare_environment()
    replay = Replay(
        schedule,
        rp,
        out.resolve(),
        sets=a.set,
        images=a.images,
        frame_timeout=a.frame_timeout,
        quiet=a.quiet,
        argv=["vs-replay", *argv],
    )
    replay.stop_request.install()
    return replay.execute()


if __name__ == "__main__":
    sys.exit(main())
