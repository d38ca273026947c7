"""``vs-run``: the suite's small orchestrator (``launch`` is not available from PyPI).

    vs-run [run] SCENARIO [--mff off|on|hand|hand_target] [--feedforward none|goal|goal_target]
                 [--preset paper|suite] [--set key=value ...] [--out DIR] [--quiet]
    vs-run --list
    vs-run reproduce [...]     (all paper experiments ± MFF, then docs/RESULTS.md; alias vs-run --reproduce)
    vs-run sweep FILE [...]    (a grid of overrides x seeds, locally or on Dask; alias vs-run --sweep)

``run`` is the default command: a first word that is not a command is the scenario. Each command has its own
``--help``.

It gives the run its own ROS graph (a leased ROS_DOMAIN_ID and localhost discovery), starts the recorder
and every node of the scenario as its own process with its parameters, waits until each one is up, shows
progress (sim time, real-time factor, pose error, fitness), stops the graph after the scenario's duration
(SIGINT, then SIGTERM/SIGKILL after a grace period), keeps one log file per node and the MCAP, and runs
the analysis. If a node dies (and may not respawn) or hangs, it stops everything, keeps the MCAP and logs,
and exits non-zero naming the node and its log. Ctrl-C stops the whole graph cleanly.

Respawns (``respawn: true`` on a node, or on ``record``): the dead node is started again after its
``respawn_delay``; a lockstep sim runs on ``RESPAWN_SETTLE_S`` (the arm comes to rest), then holds until the
recorder has matched the new node's publishers. A respawned sim goes on from its state at its last frame
(``sim_state.json``, vs_sim.resume): the same sim time, arm and commands; that frame is published again. A
respawned recorder writes the next part of the recording (``run.1.mcap``, ``run.2.mcap`` ...; vs-analyze reads
them all from ``run.mcap``). Each respawn is logged and listed in ``vs_run.json`` (``respawns``: node, exit
code, wall and sim time). A recorder that stops because the OS refused a write (a full disk) is not respawned:
the run fails saying so.

Exit codes: 0 ok, 1 a node died or hung, 2 bad scenario or arguments, 130 interrupted.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import signal
import sys
import time
from collections.abc import Callable
from datetime import UTC, datetime
from pathlib import Path

import yaml

from vs_interfaces.contract import TOPICS
from vs_interfaces.provenance import git_commit
from vs_interfaces.runtime import prepare_environment

from . import presets, reproduce, sweep
from . import scenario as sc
from .graph import NodeProcess, ProcessGraph
from .interrupt import StopRequest

REPO = Path(__file__).resolve().parent.parent
SAMPLE_PERIOD_S = 0.25  # the observer takes the graph's newest messages this often (wall clock)


def _cpu_s() -> float:
    """This process's CPU seconds (user + system, every thread)."""
    import resource

    ru = resource.getrusage(resource.RUSAGE_SELF)
    return ru.ru_utime + ru.ru_stime


class SimFinished(Exception):
    """vs-sim exited by itself (code 0): it reached the duration it was given."""


class RunFailed(RuntimeError):
    def __init__(self, node: str, message: str, log: Path | None):
        super().__init__(message)
        self.node, self.log = node, log


class Observer:
    """The orchestrator's own rclpy node in the run's graph: readiness and progress.

    It samples the graph rather than following every message: its subscriptions keep only the newest message
    (depth 1), and ``spin`` takes what is there every ``SAMPLE_PERIOD_S`` (at most one callback per
    subscription), sleeping in between; a frame's worth of messages costs it nothing."""

    def __init__(self, graph: ProcessGraph, stop: StopRequest | None = None):
        import rclpy
        from rosgraph_msgs.msg import Clock

        from vs_interfaces.msg import PoseEstimate, ServoStatus
        from vs_interfaces.ros_main import SuiteNode

        for k in ("ROS_AUTOMATIC_DISCOVERY_RANGE", "FASTRTPS_DEFAULT_PROFILES_FILE", "ROS_LOG_DIR"):
            if k in graph.env:
                os.environ[k] = graph.env[k]
        self._rclpy = rclpy
        self.context = rclpy.Context()
        from rclpy.signals import SignalHandlerOptions

        # no rclpy signal handlers: Ctrl-C reaches vs-run's StopRequest, acted on between two spin_once
        self.stop = stop or StopRequest()
        rclpy.init(context=self.context, domain_id=graph.domain_id, signal_handler_options=SignalHandlerOptions.NO)
        self.node = SuiteNode("vs_run", context=self.context)  # its callbacks counted (``node.meter``)
        # a sampler, not a node: every SAMPLE_PERIOD_S it takes each subscription's newest message. The suite's
        # EventsExecutor queues an event per arrival, more than such sampling drains, and grows without bound
        # (benchmarks/bench_executor_backlog.py); a wait set holds each ready subscription once
        from rclpy.executors import SingleThreadedExecutor

        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.sim_time = None
        self.first_clock_wall = None
        self.last_clock_change = time.monotonic()
        self.status = None
        self.estimate = None
        self.last_estimate_wall = None
        self.last_status_wall = None
        from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
        from std_msgs.msg import String

        newest = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE)  # a sample: only the newest counts
        self.node.create_subscription(Clock, TOPICS.clock, self._on_clock, newest)
        self.node.create_subscription(ServoStatus, TOPICS.servo_status, self._on_status, newest)
        self.node.create_subscription(PoseEstimate, TOPICS.pose_estimate, self._on_estimate, newest)

        from .recorder import MATCHED_TOPIC

        self.recorder_matched: dict[str, int] | None = None
        self.recorder_matched_total: dict[str, int] = {}
        self.node.create_subscription(
            String,
            MATCHED_TOPIC,
            self._on_matched,
            QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL),
        )
        self.release_node = None

    def _on_clock(self, msg):
        t = msg.clock.sec + msg.clock.nanosec * 1e-9
        if self.sim_time is None:
            self.first_clock_wall = time.monotonic()
        if self.sim_time is None or t != self.sim_time:
            self.last_clock_change = time.monotonic()
        self.sim_time = t

    def _on_status(self, msg):
        self.status = msg
        self.last_status_wall = time.monotonic()

    def _on_matched(self, msg):
        report = json.loads(msg.data)
        self.recorder_matched = report["matched"]
        self.recorder_matched_total = report.get("matched_total", {})

    def publisher_topics(self, node_name: str) -> set[str]:
        """The topics the graph shows ``node_name`` publishing (a node killed a moment ago is still shown)."""
        try:
            return {n for n, _types in self.node.get_publisher_names_and_types_by_node(node_name, "/")}
        except Exception:  # noqa: BLE001 - rclpy raises NodeNameNonExistentError while the node is not seen
            return set()

    def publishers(self, topics) -> dict[str, int]:
        """Publishers this node's view of the graph shows, by topic."""
        return {t: self.node.count_publishers(t) for t in topics}

    def node_publishes(self, node_name: str, topics) -> bool:
        """Whether the graph shows at least one publisher of ``node_name`` on one of ``topics``."""
        return bool(self.publisher_topics(node_name) & set(topics))

    def release(self, name: str) -> None:
        """Make the node ``name`` appear in the graph (a lockstep sim waits for it before frame 0)."""
        import rclpy

        self.release_node = rclpy.create_node(name, context=self.context)

    def unrelease(self) -> None:
        """Remove the node ``release`` made (a lockstep sim with it in ``lockstep_hold_for_nodes`` holds)."""
        if self.release_node is not None:
            self.release_node.destroy_node()
            self.release_node = None

    def _on_estimate(self, msg):
        self.estimate = msg
        self.last_estimate_wall = time.monotonic()

    def spin(self, seconds: float) -> None:
        """Take the newest messages every ``SAMPLE_PERIOD_S`` for ``seconds`` (at least once)."""
        end = time.monotonic() + seconds
        while True:
            self.stop.check()  # a Ctrl-C raises here, never inside rclpy's take_message
            self._take_newest()
            left = end - time.monotonic()
            if left <= 0:
                break
            time.sleep(min(left, SAMPLE_PERIOD_S))
        self.stop.check()

    def _take_newest(self) -> None:
        # one spin_once runs at most one callback: enough of them for each subscription's one newest message
        for _ in range(sum(1 for _sub in self.node.subscriptions) + 1):
            self.executor.spin_once(timeout_sec=0.0)

    def node_names(self) -> set[str]:
        return {n for n, _ns in self.node.get_node_names_and_namespaces()}

    def close(self) -> None:
        self.executor.shutdown(timeout_sec=1.0)
        if self.release_node is not None:
            self.release_node.destroy_node()
        self.node.destroy_node()
        self._rclpy.try_shutdown(context=self.context)


#: the node name vs-run shows once the recorder has matched every publisher (a lockstep sim waits for it)
RECORDER_MATCHED_NODE = "vs_run_recorder_matched"
RECORDER_MATCH_TIMEOUT_S = 60.0
RECORDER_MATCH_STABLE_S = 0.5
#: sim s a lockstep sim runs on after a node of the loop died (its watchdog: q̇_d = 0) before it holds for the
#: respawn: the arm is at rest when the new node takes over (tests/graph/test_reliability_faults.py: at rest
#: within 0.3 s of the last command)
RESPAWN_SETTLE_S = 0.5
RESPAWN_SETTLE_WALL_S = 60.0  # ... but not longer than this wall time (a sim that stopped stepping)

STATE_NAMES = {0: "TRACKING", 1: "HOLDING_LOST_TARGET", 2: "LIMIT", 3: "STOPPED", 4: "WAITING"}


def progress_line(obs: Observer, duration: float, wall0: float) -> str:
    t = obs.sim_time or 0.0
    wall = time.monotonic() - (obs.first_clock_wall or wall0)
    rtf = t / wall if wall > 0 else 0.0
    parts = [f"t={t:6.2f}/{duration:.1f} s", f"RTF {rtf:4.2f}"]
    if obs.status is not None:
        e = obs.status.position_error
        o = obs.status.orientation_error
        parts.append(f"|e_p|={1000 * math.sqrt(e.x**2 + e.y**2 + e.z**2):7.1f} mm")
        parts.append(f"|e_eps|={math.sqrt(o.x**2 + o.y**2 + o.z**2):.4f}")
        parts.append(STATE_NAMES.get(obs.status.state, str(obs.status.state)))
    if obs.estimate is not None:
        parts.append(f"F={obs.estimate.fitness:.3f}{'' if obs.estimate.valid else ' (invalid)'}")
    return "  ".join(parts)


class Run:
    def __init__(
        self,
        s: dict,
        out: Path,
        *,
        quiet: bool = False,
        hang_timeout: float = 60.0,
        argv: list[str] | None = None,
        live: str | None = None,
        progress_interval: float | None = None,
        fault_hold: float = 0.0,
    ):
        self.s, self.out, self.quiet, self.hang_timeout = s, out, quiet, hang_timeout
        self.live = live  # HOST:PORT of a vs-foxglove server for the run (None: no live view)
        self.progress_interval = progress_interval
        self.fault_hold = fault_hold
        self.argv = argv or []
        self.graph: ProcessGraph | None = None
        self.obs: Observer | None = None
        self.respawns: dict[str, int] = {}
        self.respawn_log: list[dict] = []  # each respawn: node, exit code, wall s since the start, sim s
        self.recorded_topics: dict[str, set[str]] = {}  # node -> recorded topics it publishes (seen at the start)
        self.mcap = out / "run.mcap"
        self.sim_state = out / "sim_state.json"  # a sim with respawn: true writes its state here at every frame
        self.stop_request = StopRequest()  # main() installs its handler for SIGINT and SIGTERM
        self.t0 = time.monotonic()
        # (wall s, vs-run's CPU s, sim s) when the sim time was first seen and when the run reached its duration
        self.running_from: tuple[float, float, float] | None = None
        self.running_to: tuple[float, float, float] | None = None

    def say(self, text: str) -> None:
        if not self.quiet:
            print(f"[vs-run] {text}", flush=True)

    # -- phases -------------------------------------------------------------------------------------------
    def metadata(self) -> dict:
        s = self.s
        return {
            "scenario": s["name"],
            "scenario_file": s.get("_source", ""),
            "scenario_resolved": yaml.safe_dump({k: v for k, v in s.items() if not k.startswith("_")}),
            "mff": str(s["mff"]),
            "preset": s.get("_preset", ""),
            "seed": str(s["seed"]),
            "clock_mode": s["clock_mode"],
            "duration": str(s["duration"]),
            "parameters": json.dumps({n: sc.node_params(s, n) for n in s["nodes"]}, sort_keys=True),
            "goal": json.dumps(s.get("goal", {})),
            "git_commit": git_commit(),
            "command": " ".join(self.argv),
            "started_utc": datetime.now(UTC).isoformat(timespec="seconds"),
            "host_cpus": str(os.cpu_count()),
        }

    def start_node(self, name: str) -> NodeProcess:
        spec = self.s["nodes"][name]
        assert self.graph is not None
        if name in self.graph.nodes:
            old = self.graph.nodes.pop(name)
            old.log_path.rename(old.log_path.with_suffix(f".{self.respawns.get(name, 0)}.log"))
        params = sc.node_params(self.s, name)
        if spec["executable"] == "vs-sim":
            # the sim stops itself at the scenario's duration: every run ends at the same frame
            params.setdefault("duration", self.s["duration"])
            if spec["respawn"]:
                # its state at each frame: a respawned sim goes on from there (a new run starts from nothing)
                params.setdefault("state_file", str(self.sim_state))
                if not self.respawns.get(name, 0):
                    self.sim_state.unlink(missing_ok=True)
        if spec["executable"] == "vs-sim" and self.gated():
            for key in ("startup_wait_for_nodes", "lockstep_hold_for_nodes"):
                params[key] = [n for n in params.get(key, []) if n] + [RECORDER_MATCHED_NODE]
        return self.graph.start_node(spec["executable"], params, name=name)

    def gated(self) -> bool:
        """With a recorder (either clock mode): the sim waits for the recorder to match every publisher."""
        return bool(self.s["record"]["enabled"])

    def release_when(self, pending: Callable[[], object], stable_s: float, what: str) -> bool:
        """Hold the gated sim until ``pending()`` (what is still missing; falsy when nothing is) has stayed falsy
        for ``stable_s``, then release it. After ``RECORDER_MATCH_TIMEOUT_S`` release it anyway with a warning
        naming ``what`` and what was missing. True when it was released because nothing was missing."""
        assert self.obs is not None
        t0 = time.monotonic()
        ok_since: float | None = None
        while True:
            self.check_started()
            now = time.monotonic()
            missing = pending()
            if not missing:
                ok_since = ok_since or now
                if now - ok_since >= stable_s:
                    ok = True
                    break
            else:
                ok_since = None
            if now - t0 > RECORDER_MATCH_TIMEOUT_S:
                self.say(
                    f"warning: the recorder has not matched {what} within {RECORDER_MATCH_TIMEOUT_S:g} s "
                    f"(missing: {missing}); releasing the sim anyway, the recording may lack the first messages "
                    f"(see its 'lost' metadata)"
                )
                ok = False
                break
            self.obs.spin(0.05)
        self.obs.release(RECORDER_MATCHED_NODE)
        if ok:
            self.say(f"recorder matched {what} after {time.monotonic() - t0:.2f} s; released the sim")
        return ok

    def wait_recorder_matched(self) -> None:
        """Until the recorder has matched every publisher the graph shows on each topic it records (and every
        node of the scenario shows its publishers), stable for ``RECORDER_MATCH_STABLE_S``; then release the
        sim. Publishers the recorder has not matched lose their first messages (DDS volatile durability)."""
        assert self.obs is not None
        obs = self.obs
        if self.release_when(self.unmatched, RECORDER_MATCH_STABLE_S, "every publisher the graph shows"):
            m = obs.recorder_matched or {}
            for name, sp in self.s["nodes"].items():  # what a respawn must see matched again
                self.recorded_topics[name] = obs.publisher_topics(sc.EXECUTABLES[sp["executable"]]) & set(m)
            self.say(f"recorder matched: { ({t: n for t, n in m.items() if n}) }")

    def unmatched(self) -> object:
        """What the recorder has not matched yet (falsy: nothing): publishers the graph shows on a recorded topic
        beyond the recorder's count, and nodes of the scenario not seen publishing yet."""
        assert self.obs is not None
        obs = self.obs
        m = obs.recorder_matched
        if m is None:
            return "no report from the recorder"
        shown = obs.publishers(m)
        missing: dict = {t: (m[t], n) for t, n in shown.items() if m[t] < n}
        nodes = [sc.EXECUTABLES[sp["executable"]] for sp in self.s["nodes"].values()]
        missing.update({f"(node {n})": "publishers not seen yet" for n in nodes if not obs.node_publishes(n, m)})
        return missing

    def note_respawn(self, name: str, code: int | None) -> None:
        """Log the respawn of ``name`` (it exited with ``code``) for vs_run.json."""
        assert self.obs is not None
        self.respawn_log.append(
            {
                "node": name,
                "exit_code": code,
                "wall_s": round(time.monotonic() - self.t0, 3),
                "sim_time_s": self.obs.sim_time,
            }
        )

    def hang_checks_from_now(self) -> None:
        """A hold stopped the clock and the answers: the hang checks count from now."""
        assert self.obs is not None
        now = time.monotonic()
        self.obs.last_clock_change = now
        for attr in ("last_estimate_wall", "last_status_wall"):
            if getattr(self.obs, attr) is not None:
                setattr(self.obs, attr, now)

    def settle(self, name: str) -> None:
        """Let the sim run ``RESPAWN_SETTLE_S`` of sim time past now (the dead node's loop stopped: the arm comes
        to rest) before the hold for ``name``'s respawn; at most ``RESPAWN_SETTLE_WALL_S``."""
        assert self.obs is not None
        if self.obs.sim_time is None:
            return
        until, t0 = self.obs.sim_time + RESPAWN_SETTLE_S, time.monotonic()
        assert self.graph is not None
        others = [p for n, p in self.graph.nodes.items() if n != name]
        while (self.obs.sim_time or 0.0) < until and time.monotonic() - t0 < RESPAWN_SETTLE_WALL_S:
            if not all(p.alive() for p in others):
                return  # check_nodes acts on it
            self.obs.spin(0.05)
        self.say(
            f"the arm had {self.obs.sim_time - until + RESPAWN_SETTLE_S:.2f} s of sim time to come to rest; "
            f"holding the sim for {name}'s respawn"
        )

    def recorder_exited(self, proc: NodeProcess) -> None:
        """The recorder ended: respawn it on the recording's next part (``record.respawn``) or fail the run
        saying why (a write the OS refused is never respawned: the next part would fail the same way)."""
        from .recorder import WRITE_FAILED_EXIT

        assert self.obs is not None
        rec, part = self.s["record"], self.mcap_part(self.respawns.get("recorder", 0))
        if proc.returncode == WRITE_FAILED_EXIT:
            raise RunFailed("recorder", f"the recorder stopped: {write_failure(proc.log_path, part)}", proc.log_path)
        n = self.respawns.get("recorder", 0)
        if not (rec["respawn"] and n < rec["max_respawns"]):
            raise RunFailed("recorder", f"node 'recorder' died (exit code {proc.returncode})", proc.log_path)
        self.respawns["recorder"] = n + 1
        self.note_respawn("recorder", proc.returncode)
        hold = self.gated() and self.s["clock_mode"] == "lockstep"
        if hold:
            self.obs.unrelease()  # the lockstep sim holds at its next frame until the new recorder has matched all
        self.say(
            f"recorder exited with code {proc.returncode}; respawning ({n + 1}/{rec['max_respawns']}) in "
            f"{rec['respawn_delay']:.1f} s: {part.name} ends here, the recording goes on in "
            f"{self.mcap_part(n + 1).name}"
        )
        self.obs.recorder_matched, self.obs.recorder_matched_total = None, {}
        self.obs.spin(rec["respawn_delay"])
        self.start_recorder()
        self.say("recorder respawned")
        if hold:
            self.release_when(self.unmatched, RECORDER_MATCH_STABLE_S, "every publisher the graph shows")
            self.hang_checks_from_now()

    def wait_recorder_matched_again(self, name: str, total0: dict[str, int]) -> None:
        """After a respawn: until the recorder has matched a new publisher on each recorded topic the dead node
        published (``matched_total`` grew past ``total0``); then release the held sim."""
        assert self.obs is not None
        obs = self.obs

        def pending() -> list[str]:
            total = obs.recorder_matched_total
            return sorted(t for t, n in total0.items() if total.get(t, 0) <= n)

        self.release_when(pending, 0.0, f"the respawned {name}'s publishers ({sorted(total0)})")

    def check_started(self) -> None:
        assert self.graph is not None
        for name, proc in self.graph.nodes.items():
            if not proc.alive():
                spec = self.s["nodes"].get(name)
                if self.running_from is not None and spec and spec["executable"] == "vs-sim" and proc.returncode == 0:
                    raise SimFinished  # it reached the duration while a respawned node was coming up
                raise RunFailed(name, f"node {name!r} exited with code {proc.returncode} while starting", proc.log_path)

    def wait_ready(self, name: str, node_name: str, timeout: float) -> None:
        assert self.obs is not None and self.graph is not None
        end = time.monotonic() + timeout
        proc = self.graph.nodes[name]
        while node_name not in self.obs.node_names():
            if not proc.alive():
                raise RunFailed(name, f"node {name!r} exited with code {proc.returncode} while starting", proc.log_path)
            if time.monotonic() > end:
                raise RunFailed(name, f"node {name!r} did not come up within {timeout:.0f} s", proc.log_path)
            self.obs.spin(0.1)

    def mcap_part(self, n: int) -> Path:
        """The recording's part ``n``: run.mcap, then run.1.mcap, run.2.mcap ... (one per respawned recorder)."""
        return self.mcap if n == 0 else self.mcap.with_name(f"{self.mcap.stem}.{n}{self.mcap.suffix}")

    def mcap_parts(self) -> list[Path]:
        return [p for p in map(self.mcap_part, range(self.respawns.get("recorder", 0) + 1)) if p.exists()]

    def start_recorder(self) -> None:
        """Start vs-record on the recording's next part (the first: run.mcap) and wait until it is up."""
        assert self.graph is not None
        rec = self.s["record"]
        part = self.respawns.get("recorder", 0)
        if "recorder" in self.graph.nodes:
            old = self.graph.nodes.pop("recorder")
            old.log_path.rename(old.log_path.with_suffix(f".{part}.log"))
        meta = self.metadata()
        if part:
            meta["recording_part"] = str(part)
        self.graph.start_node(
            "vs-record",
            {
                "output": str(self.mcap_part(part)),
                "topics": rec["topics"] or [""],
                "images": rec["images"],
                "image_every_n": rec["image_every_n"],
                "flush_interval": rec["flush_interval"],
                "metadata_json": json.dumps(meta),
            },
            name="recorder",
        )
        self.wait_ready("recorder", sc.RECORDER_NODE, 60.0)

    def start_all(self) -> None:
        assert self.graph is not None
        rec = self.s["record"]
        if rec["enabled"]:
            self.start_recorder()
            self.say("recorder up")
        if self.live:
            host, _, port = self.live.rpartition(":")
            self.graph.start_node("vs-foxglove", {"host": host or "127.0.0.1", "port": int(port)}, name="foxglove")
            self.wait_ready("foxglove", "vs_foxglove", 60.0)
            self.say(f"live view: Foxglove WebSocket on ws://{host or '127.0.0.1'}:{port}")
        for name in sc.start_order(self.s):
            spec = self.s["nodes"][name]
            self.start_node(name)
            self.wait_ready(name, sc.EXECUTABLES[spec["executable"]], spec["ready_timeout"])
            self.say(f"{name} ({spec['executable']}) up")
        if self.gated():
            self.wait_recorder_matched()

    def check_nodes(self) -> None:
        assert self.graph is not None and self.obs is not None
        for name, proc in list(self.graph.nodes.items()):
            if proc.alive():
                continue
            if name == "recorder":
                self.recorder_exited(proc)
                continue
            spec = self.s["nodes"].get(name)
            if spec and spec["executable"] == "vs-sim" and proc.returncode == 0:
                raise SimFinished  # it reached the scenario's duration and shut down
            n = self.respawns.get(name, 0)
            if spec and spec["respawn"] and n < spec["max_respawns"]:
                self.respawns[name] = n + 1
                self.note_respawn(name, proc.returncode)
                self.say(
                    f"{name} exited with code {proc.returncode}; respawning ({n + 1}/{spec['max_respawns']}) "
                    f"in {spec['respawn_delay']:.1f} s"
                )
                # a gated lockstep sim holds until the recorder has matched the new node's publishers too
                # (else the recording lacks its first messages); a respawned sim waits for the same release
                # before its first frame (its start gate), and goes on from its state_file
                hold = self.gated() and self.s["clock_mode"] == "lockstep"
                if hold:
                    if spec["executable"] != "vs-sim":
                        self.settle(name)
                    self.obs.unrelease()
                    node_name = sc.EXECUTABLES[spec["executable"]]
                    # what it published at the start (empty when the start gate timed out) and what the graph
                    # still shows of it now (its writers stay until their lease ends; empty if already gone)
                    topics = self.recorded_topics.get(name, set()) | (
                        self.obs.publisher_topics(node_name) & set(self.obs.recorder_matched or {})
                    )
                    total0 = {t: self.obs.recorder_matched_total.get(t, 0) for t in topics}
                self.obs.spin(spec["respawn_delay"])
                self.start_node(name)
                self.wait_ready(name, sc.EXECUTABLES[spec["executable"]], spec["ready_timeout"])
                self.say(f"{name} respawned")
                if hold:
                    self.wait_recorder_matched_again(name, total0)
                    self.hang_checks_from_now()
                continue
            raise RunFailed(name, f"node {name!r} died (exit code {proc.returncode})", proc.log_path)
        # hangs: the clock must advance, and recognition/servo must keep answering while it does
        now = time.monotonic()
        if self.obs.sim_time is not None and now - self.obs.last_clock_change > self.hang_timeout:
            sim = next((n for n, sp in self.s["nodes"].items() if sp["executable"] == "vs-sim"), "sim")
            raise RunFailed(
                sim,
                f"sim time has not advanced for {self.hang_timeout:.0f} s (node {sim!r} hung?)",
                self.graph.nodes[sim].log_path if sim in self.graph.nodes else None,
            )
        for exe, last, what in (
            ("vs-recognition", self.obs.last_estimate_wall, "pose estimate"),
            ("vs-servo", self.obs.last_status_wall, "servo status"),
        ):
            name = next((n for n, sp in self.s["nodes"].items() if sp["executable"] == exe), None)
            if name is None or self.obs.first_clock_wall is None:
                continue
            ref = last if last is not None else self.obs.first_clock_wall
            if now - ref > self.hang_timeout and self.respawns.get(name, 0) == 0:
                raise RunFailed(
                    name,
                    f"no {what} for {self.hang_timeout:.0f} s while the clock runs (node {name!r} hung?)",
                    self.graph.nodes[name].log_path,
                )

    def monitor(self) -> None:
        assert self.obs is not None
        wall0 = time.monotonic()
        last_print = 0.0
        tty = sys.stdout.isatty()
        while self.obs.sim_time is None or self.obs.sim_time < self.s["duration"]:
            self.obs.spin(SAMPLE_PERIOD_S)
            if self.obs.sim_time is not None and self.running_from is None:
                self.running_from = (time.monotonic(), _cpu_s(), self.obs.sim_time)
            try:
                self.check_nodes()
            except SimFinished:
                self.obs.spin(0.2)  # the last /clock
                break
            if self.obs.sim_time is None and time.monotonic() - wall0 > self.hang_timeout:
                raise RunFailed("sim", f"no /clock within {self.hang_timeout:.0f} s", None)
            now = time.monotonic()
            every = self.progress_interval or (1.0 if tty else 5.0)
            if not self.quiet and now - last_print >= every:
                last_print = now
                line = progress_line(self.obs, self.s["duration"], wall0)
                print(("\r" + line) if tty else f"[vs-run] {line}", end="" if tty else "\n", flush=True)
        if tty and not self.quiet:
            print()
        self.running_to = (time.monotonic(), _cpu_s(), self.obs.sim_time)
        self.say(f"reached {self.s['duration']:.1f} s of sim time in {time.monotonic() - wall0:.1f} s wall")

    def hold_after_fault(self) -> None:
        """Keep the surviving nodes running ``fault_hold`` wall seconds after a fault, so that the recording
        shows what the arm does without the dead node (the sim's watchdog brings it to rest)."""
        if self.obs is None:
            return
        end = time.monotonic() + self.fault_hold
        while time.monotonic() < end:
            try:
                self.obs.spin(min(0.1, max(0.0, end - time.monotonic())))
            except KeyboardInterrupt:
                return

    def stop(self) -> dict:
        """Stop the scenario's nodes first (the sim first: no new data), the recorder last."""
        assert self.graph is not None
        codes = {}
        order = [n for n in reversed(sc.start_order(self.s)) if n in self.graph.nodes]
        for n in order:
            self.graph.nodes[n].signal(signal.SIGINT)
        for n in order:
            codes[n] = self.graph.nodes[n].stop(grace=10.0, interrupted=True)
        if "recorder" in self.graph.nodes:
            if self.obs is not None:
                self.obs.spin(0.5)
            codes["recorder"] = self.graph.nodes["recorder"].stop(grace=20.0)
        if "foxglove" in self.graph.nodes:
            codes["foxglove"] = self.graph.nodes["foxglove"].stop(grace=5.0)
        return codes

    def execute(self) -> int:
        self.out.mkdir(parents=True, exist_ok=True)
        (self.out / "scenario.yaml").write_text(
            yaml.safe_dump({k: v for k, v in self.s.items() if not k.startswith("_")}, sort_keys=False)
        )
        self.graph = ProcessGraph(self.out)
        self.say(
            f"scenario {self.s['name']} (mff {self.s['mff']}, {self.s['clock_mode']}, "
            f"{self.s['duration']:.1f} s sim) in {self.out} on ROS_DOMAIN_ID={self.graph.domain_id}"
        )
        code = 0
        failure: RunFailed | None = None
        self.stop_request.armed = True
        try:
            self.obs = Observer(self.graph, self.stop_request)
            self.start_all()
            self.monitor()
        except RunFailed as exc:
            failure = exc
            code = 1
            if self.fault_hold > 0:
                print(
                    f"[vs-run] {exc}: keeping the rest of the graph {self.fault_hold:g} s (--fault-hold), then "
                    f"stopping it",
                    file=sys.stderr,
                    flush=True,
                )
                self.hold_after_fault()
            else:
                print(f"[vs-run] {exc}: stopping the graph", file=sys.stderr, flush=True)  # at once, before the stop
        except KeyboardInterrupt:
            self.say("interrupted: stopping the graph")
            code = 130
        finally:
            codes = self.stop()
            final = self.obs.status if self.obs is not None else None
            if self.obs is not None:
                self.write_own_figures()
                self.obs.close()
            self.graph.close()
            self.stop_request.armed = False
        if self.stop_request.requested and code == 0:
            self.say("interrupted while stopping the graph")
            code = 130
        bad = {n: c for n, c in codes.items() if c not in (0, None, -signal.SIGINT)}
        if bad and code == 0:
            self.say(f"warning: nodes exited with non-zero codes at stop: {bad}")
        if failure is not None:
            log = f"; see its log: {failure.log}" if failure.log else ""
            print(f"[vs-run] FAILED: {failure}{log}", file=sys.stderr, flush=True)
        self.say(f"logs: {self.graph.log_dir}")
        for p in self.mcap_parts():
            self.say(f"MCAP: {p} ({p.stat().st_size / 1e6:.1f} MB)")
        if final is not None:
            e, o = final.position_error, final.orientation_error
            self.say(
                f"last servo status: position error [{1000 * e.x:.1f}, {1000 * e.y:.1f}, {1000 * e.z:.1f}] mm, "
                f"orientation error [{o.x:.4f}, {o.y:.4f}, {o.z:.4f}], "
                f"state {STATE_NAMES.get(final.state, final.state)}"
            )
        if code != 130 and self.mcap.exists():
            self.analyze()
        return code

    def write_own_figures(self) -> None:
        """``vs_run.json`` in the run's folder: what vs-run itself spent (its process CPU, its observer node's
        callbacks by kind), for the whole-graph benchmarks."""
        assert self.obs is not None
        meter = self.obs.node.meter
        doc: dict = {
            "cpu_s": _cpu_s(),
            "wall_s": time.monotonic() - self.t0,
            "observer_callbacks": meter.total,
            "observer_callbacks_by_kind": dict(meter.callbacks),
            "sim_time_s": self.obs.sim_time,
            "respawns": self.respawn_log,
            "recording_parts": [p.name for p in self.mcap_parts()],
        }
        if self.running_from is not None and self.running_to is not None:
            (w0, c0, s0), (w1, c1, s1) = self.running_from, self.running_to
            doc["while_running"] = {"wall_s": w1 - w0, "cpu_s": c1 - c0, "sim_s": (s1 or 0.0) - s0}
        try:
            (self.out / "vs_run.json").write_text(json.dumps(doc, indent=1) + "\n")
        except OSError as exc:  # a full disk: the run's own figures are lost, the run's outcome is not
            print(f"[vs-run] could not write vs_run.json: {exc}", file=sys.stderr, flush=True)

    def analyze(self) -> None:
        try:
            from vs_analysis.report import summarize_run
        except ImportError:
            return
        try:
            summary = summarize_run(self.mcap, self.out)
        except Exception as exc:  # the run itself is done; report the analysis problem and keep the files
            print(f"[vs-run] analysis failed: {exc}", file=sys.stderr, flush=True)
            return
        for line in summary.splitlines():
            self.say(line)


def write_failure(log: Path, mcap: Path) -> str:
    """Why the recorder stopped writing ``mcap``: its own ``stopped recording:`` line when its log has it (a
    full disk may have cut the log too), and the space left on the file's filesystem."""
    why = f"it could not write {mcap} (no space left on the device, or an I/O error)"
    try:
        lines = [line for line in log.read_text(errors="replace").splitlines() if "stopped recording:" in line]
        if lines:
            why = lines[-1].split("stopped recording:", 1)[1].strip()
    except OSError:
        pass
    try:
        st = os.statvfs(mcap)
        why += f"; {st.f_bavail * st.f_frsize / 1e6:.1f} MB free on its filesystem"
    except OSError:
        pass
    return why


#: The subcommands; a first word that is none of them (nor -h/--help) is the scenario of ``run``.
COMMANDS = ("run", "reproduce", "sweep")


def build_parser() -> tuple[argparse.ArgumentParser, dict[str, argparse.ArgumentParser]]:
    """``vs-run``'s parser and its subcommands' (``run``: one scenario; ``reproduce``: every paper experiment)."""
    top = argparse.ArgumentParser(
        prog="vs-run",
        description=__doc__.split("\n\n")[0].replace("``", ""),
        usage="vs-run [run] SCENARIO [options] | vs-run --list | vs-run reproduce [options] | vs-run sweep FILE",
        epilog="Each command has its own --help (vs-run run --help, vs-run reproduce --help). A first word that is "
        "no command is run's: vs-run e1_step is vs-run run e1_step.",
    )
    sub = top.add_subparsers(title="commands", dest="command", metavar="COMMAND", required=True)
    ap = sub.add_parser(
        "run",
        prog="vs-run [run]",
        help="run one scenario (the default command)",
        description="Run one scenario (a built-in name or a YAML file) in its own ROS graph: every node a process, "
        "the MCAP recorded, the analysis at the end.",
    )
    ap.add_argument("scenario", nargs="?", help="built-in scenario name or path to a YAML file")
    ap.add_argument(
        "--mff",
        choices=("on", "off", "hand", "hand_target"),
        help="motion feed-forward in the recogniser (on = hand, Eq. 2-3; hand_target adds J_N, Eq. 1)",
    )
    ap.add_argument(
        "--feedforward",
        choices=("none", "goal", "goal_target"),
        help="the servo's feed-forward (sets nodes.<vs-servo>.params.feedforward; none = the paper)",
    )
    ap.add_argument(
        "--preset",
        metavar="NAME",
        help="the whole experiment as the paper or the suite does it: "
        + " | ".join(presets.names())
        + " (vs_bringup/presets.py; --set still overrides)",
    )
    ap.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override a scenario value, e.g. duration=5 or nodes.servo.params.k_pp=2.0 (node "
        "parameters are checked against the node's table before anything starts)",
    )
    ap.add_argument("--out", type=Path, help="output directory (default runs/<scenario>-<mff>-<time>)")
    ap.add_argument("--quiet", action="store_true")
    ap.add_argument(
        "--live",
        nargs="?",
        const="127.0.0.1:8765",
        metavar="[HOST:]PORT",
        help="also serve the run live to the Foxglove app (vs-foxglove; default 127.0.0.1:8765)",
    )
    ap.add_argument("--hang-timeout", type=float, default=60.0, help="wall seconds without progress = hung")
    ap.add_argument(
        "--progress-interval",
        type=float,
        metavar="S",
        help="wall seconds between progress lines (default 1 on a terminal, 5 otherwise)",
    )
    ap.add_argument(
        "--fault-hold",
        type=float,
        default=0.0,
        metavar="S",
        help="after a node dies or hangs, keep the rest of the graph running this many wall seconds "
        "before stopping it (the recording then shows the arm coming to rest); default 0",
    )
    ap.add_argument("--list", action="store_true", help="list the built-in scenarios")
    parsers = {"run": ap}
    for name, mod, what in (
        ("reproduce", reproduce, "run every paper experiment and write the results documents"),
        ("sweep", sweep, "run a grid of scenario overrides x seeds, locally or on Dask"),
    ):
        sub_ap = sub.add_parser(name, prog=mod.PROG, help=f"{what} (alias: --{name})", description=mod.DESCRIPTION)
        parsers[name] = mod.add_arguments(sub_ap)
    return top, parsers


def with_command(argv: list[str]) -> list[str]:
    """``argv`` with its subcommand first: ``--reproduce`` as the first word is ``reproduce``; a first word that is
    no command (a scenario, ``--list``, an option of ``run``) gets ``run`` before it."""
    if argv[:1] in (["--reproduce"], ["--sweep"]):
        return [argv[0][2:], *argv[1:]]
    if argv[:1] and argv[0] in (*COMMANDS, "-h", "--help"):
        return argv
    return ["run", *argv]


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    top, parsers = build_parser()
    a = top.parse_args(with_command(argv))
    if a.command == "reproduce":
        return reproduce.execute(a, parsers["reproduce"])
    if a.command == "sweep":
        return sweep.execute(a, parsers["sweep"])
    ap = parsers["run"]
    if a.list:
        for n in sc.builtin_names():
            print(n)
        return 0
    if not a.scenario:
        ap.error("a scenario is required (or --list; every paper experiment: vs-run reproduce)")
    try:
        s = sc.load(a.scenario, sets=a.set, mff=a.mff, preset=a.preset)
        if a.feedforward is not None:
            servos = [n for n, sp in s["nodes"].items() if sp["executable"] == "vs-servo"]
            if not servos:
                raise sc.ScenarioError(f"--feedforward {a.feedforward}: scenario {s['name']} has no vs-servo node")
            for n in servos:
                s["nodes"][n]["params"]["feedforward"] = a.feedforward
    except sc.ScenarioError as exc:
        print(f"vs-run: {exc}", file=sys.stderr)
        return 2
    stamp = datetime.now().strftime("%Y%m%d-%H%M%S")
    tag = f"-{a.preset}" if a.preset else ""
    out = a.out or Path("runs") / f"{s['name']}{tag}-mff{s['mff']}-{stamp}"
    prepare_environment()
    if a.live is not None and not a.live.rpartition(":")[2].isdigit():
        print(f"vs-run: --live {a.live}: expected [HOST:]PORT", file=sys.stderr)
        return 2
    if a.progress_interval is not None and not a.progress_interval > 0:
        ap.error("--progress-interval must be > 0")
    run = Run(
        s,
        out.resolve(),
        quiet=a.quiet,
        hang_timeout=a.hang_timeout,
        argv=["vs-run"] + argv,
        live=a.live,
        progress_interval=a.progress_interval,
        fault_hold=max(0.0, a.fault_hold),
    )
    # Ctrl-C and SIGTERM stop the graph cleanly, also when vs-run was started with SIGINT ignored
    run.stop_request.install()
    return run.execute()


if __name__ == "__main__":
    sys.exit(main())
