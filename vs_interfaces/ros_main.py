"""What every vs-suite node's ``main()`` shares: init, spin, clean shutdown (ros2/demos style).

``run(factory)`` prepares the environment (Fast DDS profile, log dir), makes sim time the default
(``use_sim_time:=true`` unless the command line says otherwise), builds the node, spins it, and shuts
down cleanly on Ctrl-C (SIGINT) or SIGTERM. A node whose parameters are invalid raises ``ValueError`` from
its constructor: ``run`` logs it as one clear error line and exits with status 2 before anything runs.

A callback that raises (a bug, or rclpy's own time source on a ``/clock`` with negative seconds) does not
kill the node, nor does it pass in silence: ``CallbackFailures`` counts it by exception type and logs the
first of each type with its traceback (then one throttled line), and the node's ``/diagnostics`` status
turns ERROR with the count.

``NodeHealth`` is what every node reports on ``TOPICS.diagnostics`` (diagnostic_msgs/DiagnosticArray, about
1 Hz of wall clock, and at once after a callback failure): its ``BadInput`` counts, its callback failures and
the node's own counters, as ``vs_interfaces.health`` rates them (OK / WARN / ERROR). A node builds one in
its constructor (``self.health = NodeHealth(self, counters)``; ``run`` gives one to a node that has none).
It also declares ``vs_interfaces.health.HEALTH_SPECS``: ``fault_inject_raise:=<topic>`` makes that
subscription's callback raise on every message (fault injection for tests; refused at start when the node
does not subscribe to that topic).

``BadInput`` keeps the count of rejected messages per kind and logs one throttled line per kind.
"""

from __future__ import annotations

import sys
import threading
import time
import traceback
from collections import Counter
from collections.abc import Callable

from .health import HEALTH_SPECS, Counters, HealthMonitor, Report
from .runtime import prepare_environment

DIAGNOSTICS_PERIOD_S = 1.0  # wall clock
DIAGNOSTICS_MIN_GAP_S = 0.1  # an extra report after a callback failure comes no sooner than this


def _with_sim_time_default(argv: list[str], sim_time: bool) -> list[str]:
    if not sim_time:
        return argv
    # A first --ros-args section with the default; a later -p use_sim_time:=... from the user wins.
    return [argv[0], "--ros-args", "-p", "use_sim_time:=true"] + list(argv[1:])


def run(factory: Callable[[], object], args: list[str] | None = None, *, sim_time: bool = True) -> int:
    prepare_environment()
    import rclpy
    from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor

    argv = list(sys.argv if args is None else args)
    rclpy.init(args=_with_sim_time_default(argv, sim_time))
    node = None
    try:
        try:
            node = factory()
            health = getattr(node, "health", None)
            if not isinstance(health, NodeHealth):
                health = node.health = NodeHealth(node)
            health.inject_faults()
        except ValueError as exc:  # invalid parameters: refuse to start
            rclpy.logging.get_logger(argv[0].rsplit("/", 1)[-1]).error(f"refusing to start: {exc}")
            return 2
        executor = SingleThreadedExecutor()
        executor.add_node(node)
        while rclpy.ok():
            try:
                executor.spin_once(timeout_sec=0.5)
            except (KeyboardInterrupt, ExternalShutdownException):
                break
            except Exception as exc:  # noqa: BLE001 - one failing callback must not kill the node
                if not rclpy.ok():  # SIGINT/SIGTERM shut the context down while a callback ran: not a failure
                    break
                # counted, logged with its traceback (then throttled), ERROR on /diagnostics; keep running
                health.failures.failed(exc)
                health.publish_soon()
        return 0
    finally:
        if node is not None:
            close = getattr(node, "close", None)
            if callable(close):
                close()
            node.destroy_node()
        rclpy.try_shutdown()


def declare_parameters(node, specs, defaults: dict | None = None) -> dict:
    """Declare every parameter of a table (``vs_interfaces.params.ParamSpec``) on ``node``, with its
    description, constraints and (for a number with both bounds finite) its ROS range, and return the values
    given at start (``defaults`` overrides a spec's default, e.g. limits read from the URDF). Ints are
    accepted for float parameters (dynamic typing; the table's checker cleans them). A value outside a ROS
    range raises ``ValueError`` naming the parameter (exit code 2 in ``run``)."""
    from rcl_interfaces.msg import ParameterDescriptor
    from rclpy.exceptions import InvalidParameterValueException

    values = {}
    for spec in specs:
        desc = ParameterDescriptor(
            description=spec.description,
            additional_constraints=spec.constraints,
            dynamic_typing=True,
            **ros_range(spec),
        )
        default = (defaults or {}).get(spec.name, spec.default)
        try:
            values[spec.name] = node.declare_parameter(spec.name, default, desc).value
        except InvalidParameterValueException:  # the descriptor's range
            raise ValueError(f"parameter {spec.name} is outside [{spec.min:g}, {spec.max:g}]") from None
    return values


def wait_publishers_matched(
    node,
    publishers,
    timeout: float,
    poll: float = 0.02,
    settle: float = 0.0,
    subscriber_nodes=(),
    *,
    clock=time.monotonic,
    sleep=time.sleep,
) -> dict[str, object]:
    """Block (a worker thread, not a callback) until each publisher has matched, on the writer side, every
    subscription the graph shows on its topic, or ``timeout`` wall seconds passed. A node that comes up in a
    running graph (a respawned one) loses what it publishes before its writers matched the readers (DDS
    volatile durability), even after the readers reported the match. With ``settle`` > 0 the state must also
    hold that long with the subscriber counts unchanged (a joining node's graph may not show every reader yet).
    ``subscriber_nodes``: nodes that must also be seen subscribing to every one of the publishers' topics (their
    subscriptions then count among the matched ones; a joining node discovers each reader on its own, so one
    topic's reader says nothing of another's): a joining node's discovery can take longer than any settle time to
    show a reader, under load (issue #17: a respawned recogniser lost its first estimates to the recorder after a
    0.5 s settle). Returns what is still missing: ``{topic: (matched, shown)}`` and ``{"node NAME": [topics it is
    not seen subscribing to]}`` (empty: all matched). ``clock`` / ``sleep``: wall seconds (a test's own clock)."""
    end = clock() + timeout
    since: float | None = None  # when the state became all-matched with the current subscriber counts
    counts: list[int] | None = None
    topics = {p.topic_name for p in publishers}
    while True:
        shown = [node.count_subscribers(p.topic_name) for p in publishers]
        short: dict[str, object] = dict(unmatched_publishers(node, publishers, shown))
        for name in subscriber_nodes:
            unseen = sorted(topics - subscribed_topics(node, name))
            if unseen:
                short[f"node {name}"] = unseen
        now = clock()
        if short:
            since = None
        elif since is None or shown != counts:
            since = now
        counts = shown
        if (since is not None and now - since >= settle) or now >= end:
            return short
        sleep(poll)


def subscribed_topics(node, name: str, namespace: str = "/") -> set[str]:
    """The topics the graph shows node ``name`` subscribing to (empty while the node is not seen)."""
    from rclpy.node import NodeNameNonExistentError

    try:
        return {t for t, _types in node.get_subscriber_names_and_types_by_node(name, namespace)}
    except NodeNameNonExistentError:  # the node is not seen (yet)
        return set()


def unmatched_publishers(node, publishers, shown: list[int] | None = None) -> dict[str, tuple[int, int]]:
    """The publishers that have matched (writer side) fewer subscriptions than the graph shows on their topic:
    ``{topic: (matched, shown)}``. ``shown``: the graph's subscriber count per publisher, if already queried."""
    if shown is None:
        shown = [node.count_subscribers(p.topic_name) for p in publishers]
    return {p.topic_name: (m, n) for p, n in zip(publishers, shown) if (m := p.get_subscription_count()) < n}


def ros_range(spec) -> dict:
    """The descriptor's ``floating_point_range`` / ``integer_range`` of a number spec with finite bounds."""
    import math

    from rcl_interfaces.msg import FloatingPointRange, IntegerRange

    lo, hi = spec.min, spec.max
    if lo is None or hi is None or not (math.isfinite(lo) and math.isfinite(hi)) or spec.choices:
        return {}
    if spec.kind == "float":
        return {"floating_point_range": [FloatingPointRange(from_value=float(lo), to_value=float(hi), step=0.0)]}
    if spec.kind == "int" and lo == int(lo) and hi == int(hi):
        return {"integer_range": [IntegerRange(from_value=int(lo), to_value=int(hi), step=1)]}
    return {}


class BadInput:
    """Counts rejected inputs per kind and logs one line per kind at most every ``period`` seconds."""

    def __init__(self, logger, period: float = 2.0):
        self._logger = logger
        self._period = period
        self._last: dict[str, float] = {}
        self.counts: Counter[str] = Counter()

    def reject(self, kind: str, detail: str, level: str = "warn") -> None:
        self.counts[kind] += 1
        now = time.monotonic()
        if now - self._last.get(kind, -1e18) >= self._period:
            self._last[kind] = now
            text = f"[{kind}] {detail} (rejected {self.counts[kind]} so far)"
            # one call site per severity: rclpy refuses a severity change at the same call site
            if level == "error":
                self._logger.error(text)
            elif level == "info":
                self._logger.info(text)
            else:
                self._logger.warning(text)

    def total(self) -> int:
        return sum(self.counts.values())


class CallbackFailures:
    """Counts exceptions that escaped a callback, by exception type. The first of each type is logged with
    its traceback; later ones give one throttled line (at most every ``period`` s) with the count.
    Thread-safe (a node's worker thread reports here too)."""

    def __init__(self, logger, period: float = 5.0):
        self._logger = logger
        self._period = period
        self._last: dict[str, float] = {}
        self._lock = threading.Lock()
        self.counts: Counter[str] = Counter()

    def failed(self, exc: BaseException, where: str = "a callback") -> None:
        kind = type(exc).__name__
        with self._lock:
            self.counts[kind] += 1
            n = self.counts[kind]
            now = time.monotonic()
            first = n == 1
            due = first or now - self._last.get(kind, -1e18) >= self._period
            if due:
                self._last[kind] = now
        if first:
            tb = "".join(traceback.format_exception(type(exc), exc, exc.__traceback__)).rstrip()
            self._logger.error(
                f"[callback:{kind}] {where} raised {exc!r} (the node keeps running; failure "
                f"#1 of this kind, later ones are throttled):\n{tb}"
            )
        elif due:
            self._logger.error(f"[callback:{kind}] {where} raised {exc!r} ({n} {kind} so far)")

    def snapshot(self) -> dict[str, int]:
        with self._lock:
            return dict(self.counts)


class NodeHealth:
    """One node's ``/diagnostics``: its ``BadInput`` (``bad``), its ``CallbackFailures`` (``failures``) and
    ``counters()`` (a callable giving the node's own cumulative counters: ``dropped_frames`` and
    ``late_commands`` are reported under those names, any other key as an extra value)."""

    def __init__(
        self, node, counters: Callable[[], dict[str, int]] | None = None, *, period: float = DIAGNOSTICS_PERIOD_S
    ):
        from diagnostic_msgs.msg import DiagnosticArray
        from rclpy.clock import Clock, ClockType

        from .contract import TOPICS, qos

        self.node = node
        self.bad = BadInput(node.get_logger())
        self.failures = CallbackFailures(node.get_logger())
        self._counters = counters or (lambda: {})
        self.monitor = HealthMonitor()
        self.fault_topic = declare_parameters(node, HEALTH_SPECS)["fault_inject_raise"]
        self._pub = node.create_publisher(DiagnosticArray, TOPICS.diagnostics, qos("state"))
        self._last_publish = -1e18
        self._soon = False
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        node.create_timer(period, self.publish, clock=steady)
        node.create_timer(DIAGNOSTICS_MIN_GAP_S, self._publish_if_soon, clock=steady)

    def counters(self) -> Counters:
        own = dict(self._counters())
        dropped, late = int(own.pop("dropped_frames", 0)), int(own.pop("late_commands", 0))
        return Counters(dict(self.bad.counts), self.failures.snapshot(), dropped, late, own)

    def report(self) -> Report:
        return self.monitor.report(time.monotonic(), self.counters())

    def publish(self) -> None:
        from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

        r = self.report()
        status = DiagnosticStatus(
            level=bytes([int(r.level)]),
            name=self.node.get_name(),
            message=r.message,
            hardware_id="vs-suite",
            values=[KeyValue(key=k, value=v) for k, v in r.values],
        )
        msg = DiagnosticArray(status=[status])
        msg.header.stamp = self.node.get_clock().now().to_msg()
        self._pub.publish(msg)
        self._last_publish = time.monotonic()
        self._soon = False

    def publish_soon(self) -> None:
        """Report again within ``DIAGNOSTICS_MIN_GAP_S`` (after a failure: a test or an operator sees it at once)."""
        self._soon = True

    def _publish_if_soon(self) -> None:
        if self._soon and time.monotonic() - self._last_publish >= DIAGNOSTICS_MIN_GAP_S:
            self.publish()

    def inject_faults(self) -> None:
        """``fault_inject_raise:=<topic>``: wrap that subscription's callback so that it raises (tests only)."""
        topic = self.fault_topic
        if not topic:
            return
        from rclpy.time_source import TimeSource

        # the node's own subscriptions (not rclpy's time source, which also listens to /clock)
        subs = [
            s
            for s in self.node.subscriptions
            if s.topic_name == topic and not isinstance(getattr(s.callback, "__self__", None), TimeSource)
        ]
        if not subs:
            names = sorted({s.topic_name for s in self.node.subscriptions})
            raise ValueError(
                f"parameter 'fault_inject_raise': {self.node.get_name()} subscribes to no topic "
                f"{topic!r} (its subscriptions: {names})"
            )
        for sub in subs:

            def raising(msg, _topic=topic):
                raise RuntimeError(f"fault injected by fault_inject_raise:={_topic}")

            sub.callback = raising
        self.node.get_logger().warning(
            f"FAULT INJECTION: every message on {topic} makes its callback raise (fault_inject_raise)"
        )


class TrustedClock:
    """A node's "now" that only a plausible /clock moves (``vs_interfaces.plausibility.ClockGuard``).

    With ``use_sim_time`` the node subscribes to /clock itself and passes each message through the guard; an
    implausible one (negative, nanosec >= 1e9, a jump beyond ``MAX_CLOCK_JUMP_NS``) is rejected as ``clock``
    (``bad``: one throttled line, counted on /diagnostics) and leaves :meth:`now_ns` where it was. rclpy's time
    source still takes every /clock for ``node.get_clock()``: read :meth:`now_ns` wherever a stamp is compared
    with "now". Without sim time it is the node's own (system) clock."""

    def __init__(self, node, bad: BadInput):
        from rosgraph_msgs.msg import Clock

        from .contract import TOPICS, qos
        from .plausibility import ClockGuard

        self.node, self.bad = node, bad
        self.sim_time = bool(node.get_parameter("use_sim_time").value)
        self.guard = ClockGuard()
        if self.sim_time:
            node.create_subscription(Clock, TOPICS.clock, self._on_clock, qos("clock"))

    def _on_clock(self, msg) -> None:
        from .contract import TOPICS

        try:
            self.guard.accept(msg.clock.sec, msg.clock.nanosec)
        except ValueError as exc:
            self.bad.reject("clock", f"{TOPICS.clock} ignored: {exc}")

    def now_ns(self) -> int:
        return self.guard.now_ns if self.sim_time else self.node.get_clock().now().nanoseconds
