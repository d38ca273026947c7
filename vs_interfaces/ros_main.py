"""What every vs-suite node's ``main()`` shares: init, spin, clean shutdown (ros2/demos style).

``run(factory)`` prepares the environment (Fast DDS profile, log dir), makes sim time the default
(``use_sim_time:=true`` unless the command line says otherwise), builds the node, spins it with rclpy's
``EventsExecutor`` (``VS_EXECUTOR=single``: the SingleThreadedExecutor instead, for comparison) until the
context shuts down, and shuts down cleanly on Ctrl-C (SIGINT) or SIGTERM. A node whose parameters are invalid
raises ``ValueError`` from its constructor: ``run`` logs it as one clear error line and exits with status 2
before anything runs. A node that stops itself shuts its context down and sets ``exit_code``: ``run`` exits with it.

``SuiteNode`` is the base of every suite node: each subscription, timer and service callback it creates goes
through its ``CallbackMeter``, which counts the callbacks and the messages the node publishes (both on
``/diagnostics`` as ``callbacks`` and ``published``), and keeps a callback that raises (a bug) from killing the
node or passing in silence: ``CallbackFailures`` counts it by exception type and logs the first of each type
with its traceback (then one throttled line), and the node's ``/diagnostics`` status turns ERROR with the count.

``NodeHealth`` is what every node reports on ``TOPICS.diagnostics`` (diagnostic_msgs/DiagnosticArray, every
second of wall clock, and at once after a callback failure unless a report went out less than
``DIAGNOSTICS_MIN_GAP_S`` before): its ``BadInput`` counts, its callback failures and the node's own counters,
as ``vs_interfaces.health`` rates them (OK / WARN / ERROR). A node builds one in its constructor
(``self.health = NodeHealth(self, counters)``; ``run`` gives one to a node that has none). It also declares
``vs_interfaces.health.HEALTH_SPECS``: ``fault_inject_raise:=<topic>`` makes that subscription's callback raise
on every message (fault injection for tests; refused at start when the node does not subscribe to that topic).

``CoreTime`` (``node.core_time``) sums the thread CPU a node spends in its pure core (``core_cpu_us`` on
``/diagnostics``, beside the whole process's ``process_cpu_us``). ``Deadline`` is a one-shot, re-armable timer on
the steady clock: a node waits for an event with it ("call me at this wall time unless it came") instead of
polling.

``BadInput`` keeps the count of rejected messages per kind and logs one throttled line per kind.
"""

from __future__ import annotations

import inspect
import os
import resource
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
SPIN_TIMEOUT_S = 1.0  # the longest one spin_once blocks (the loop then checks the context)


def _with_sim_time_default(argv: list[str], sim_time: bool) -> list[str]:
    if not sim_time:
        return argv
    # A first --ros-args section with the default; a later -p use_sim_time:=... from the user wins.
    return [argv[0], "--ros-args", "-p", "use_sim_time:=true"] + list(argv[1:])


EXECUTORS = ("events", "single")


def make_executor(context=None):
    """The executor every suite process spins: rclpy's ``EventsExecutor`` (C++: callbacks are dispatched as their
    events arrive, with no wait set rebuilt in Python per wake-up), or with ``VS_EXECUTOR=single`` the
    SingleThreadedExecutor (for comparison: benchmarks/bench_executor.py)."""
    kind = os.environ.get("VS_EXECUTOR", "events")
    if kind not in EXECUTORS:
        raise ValueError(f"VS_EXECUTOR={kind!r}: expected one of {EXECUTORS}")
    if kind == "single":
        from rclpy.executors import SingleThreadedExecutor

        return SingleThreadedExecutor(context=context)
    from rclpy.experimental import EventsExecutor

    return EventsExecutor(context=context)


def run(factory: Callable[[], object], args: list[str] | None = None, *, sim_time: bool = True) -> int:
    prepare_environment()
    import rclpy
    from rclpy.executors import ExternalShutdownException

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
        executor = make_executor()
        executor.add_node(node)
        while rclpy.ok():
            try:
                # spin_once in a loop, not spin(): the EventsExecutor's spin() of rclpy 7.1.6 busy-waits (a whole
                # core, no timer served); spin_once blocks until the next event
                executor.spin_once(timeout_sec=SPIN_TIMEOUT_S)
            except (KeyboardInterrupt, ExternalShutdownException):
                break
            except Exception as exc:  # noqa: BLE001 - not from a metered callback (those never raise): count it
                if not rclpy.ok():  # SIGINT/SIGTERM shut the context down while a callback ran: not a failure
                    break
                health.failures.failed(exc, "the executor")
                health.publish_soon()
    finally:
        if node is not None:
            close = getattr(node, "close", None)
            if callable(close):
                close()
            node.destroy_node()
        rclpy.try_shutdown()
    # a node that stops itself (shuts its context down) says why with a non-zero ``exit_code`` (also set by close)
    return int(getattr(node, "exit_code", 0) or 0)


class CallbackMeter:
    """Counts one node's executor callbacks by kind (``subscription``, ``timer``, ``service``, ``event``) and the
    messages its publishers send. ``wrap`` gives the callable the executor calls: it counts the call and runs
    the target; an exception is reported to ``on_failure`` (``CallbackFailures`` + an early health report) and
    does not reach the executor. ``MeteredCallback.target`` may be replaced later (fault injection, a clock
    guard in front of rclpy's time source): the executor keeps calling the same wrapper."""

    def __init__(self) -> None:
        self.callbacks: Counter[str] = Counter()
        self.published = 0
        self.on_failure: Callable[[BaseException, str], None] | None = None

    def wrap(self, kind: str, target: Callable, where: str) -> MeteredCallback:
        return MeteredCallback(self, kind, target, where)

    @property
    def total(self) -> int:
        return sum(self.callbacks.values())

    def failed(self, exc: BaseException, where: str) -> None:
        if self.on_failure is None:  # no health yet (a callback before the constructor ended): do not lose it
            raise exc
        self.on_failure(exc, where)


def _arity(fn: Callable) -> int:
    """How many positional arguments a callback takes the way rclpy calls it: 0 (a timer), 1 (a message) or 2 (a
    message and its MessageInfo; a service's request and response)."""
    try:
        sig = inspect.signature(fn)
    except (TypeError, ValueError):  # no signature (a builtin): one argument
        return 1
    for n in (1, 0, 2):
        try:
            sig.bind(*[object()] * n)
            return n
        except TypeError:
            continue
    return 1


class MeteredCallback:
    """One callback as rclpy sees it (``CallbackMeter.wrap``): counts each call and runs ``target``, which may be
    replaced later by one that takes the same arguments. It shows the target's signature (rclpy's executors decide
    from it whether a subscription also gets its MessageInfo, a timer its TimerInfo). rclpy 7.1.6's EventsExecutor
    calls a callback that takes the MessageInfo with one argument, the (message, info) tuple: it is unpacked here,
    so the target is called the same way under either executor."""

    __slots__ = ("meter", "kind", "target", "where", "arity", "__signature__")

    def __init__(self, meter: CallbackMeter, kind: str, target: Callable, where: str):
        self.meter, self.kind, self.target, self.where = meter, kind, target, where
        try:
            self.__signature__ = inspect.signature(target)
        except (TypeError, ValueError):  # no signature (a builtin): one argument
            self.__signature__ = inspect.signature(lambda msg: None)
        self.arity = next((n for n in (1, 0, 2) if _binds(self.__signature__, n)), 1)

    @property
    def __wrapped__(self) -> Callable:  # what inspect.unwrap finds behind this (and behind any wrapper of it)
        return self.target

    def __call__(self, *args):
        self.meter.callbacks[self.kind] += 1
        if self.arity == 2 and len(args) == 1 and isinstance(args[0], tuple):
            args = args[0]  # the EventsExecutor's (message, info)
        try:
            return self.target(*args)
        except Exception as exc:  # noqa: BLE001 - one failing callback must not kill the node: counted, reported
            self.meter.failed(exc, self.where)
            return None


def _binds(sig: inspect.Signature, n: int) -> bool:
    try:
        sig.bind(*[object()] * n)
        return True
    except TypeError:
        return False


def _suite_node_class():
    """``SuiteNode``, built on first use so that importing this module does not import rclpy."""
    global _SUITE_NODE
    if _SUITE_NODE is not None:
        return _SUITE_NODE
    from rclpy.node import Node
    from rclpy.publisher import Publisher

    class CountingPublisher(Publisher):
        meter: CallbackMeter | None = None

        def publish(self, msg) -> None:
            super().publish(msg)
            if self.meter is not None:
                self.meter.published += 1

    class SuiteNode(Node):
        """An rclpy Node whose callbacks go through its ``meter`` (``CallbackMeter``)."""

        def __init__(self, node_name: str, **kw):
            self.meter = CallbackMeter()
            self.core_time = CoreTime()
            super().__init__(node_name, **kw)

        def create_subscription(self, msg_type, topic, callback, qos_profile, **kw):
            events = kw.get("event_callbacks")
            if events is not None and getattr(events, "matched", None) is not None:
                events.matched = self.meter.wrap("event", events.matched, f"the matched event of {topic}")
            cb = self.meter.wrap("subscription", callback, f"the {topic} subscription")
            return super().create_subscription(msg_type, topic, cb, qos_profile, **kw)

        def create_timer(self, timer_period_sec, callback, callback_group=None, clock=None, autostart=True):
            cb = self.meter.wrap("timer", callback, f"a {timer_period_sec:g} s timer")
            return super().create_timer(timer_period_sec, cb, callback_group, clock, autostart)

        def create_service(self, srv_type, srv_name, callback, **kw):
            return super().create_service(srv_type, srv_name, self.meter.wrap("service", callback, srv_name), **kw)

        def create_publisher(self, msg_type, topic, qos_profile, **kw):
            kw.setdefault("publisher_class", CountingPublisher)
            pub = super().create_publisher(msg_type, topic, qos_profile, **kw)
            if isinstance(pub, CountingPublisher):
                pub.meter = self.meter
            return pub

    _SUITE_NODE = SuiteNode
    return SuiteNode


_SUITE_NODE = None


def __getattr__(name: str):
    if name == "SuiteNode":  # vs_interfaces.ros_main.SuiteNode: the rclpy Node subclass (rclpy imported now)
        return _suite_node_class()
    raise AttributeError(name)


def _metered_behind(callback) -> MeteredCallback | None:
    """The ``MeteredCallback`` a subscription's or timer's callback is, or wraps (None: not a suite node's)."""
    while callback is not None and not isinstance(callback, MeteredCallback):
        callback = getattr(callback, "__wrapped__", None)
    return callback


class CoreTime:
    """The CPU time a node's thread spends in its pure core (``with node.core_time: ...`` around each call of the
    core: rendering, physics, a GA generation, a control step, an MCAP write), cumulative in microseconds, on
    ``/diagnostics`` as ``core_cpu_us``: the process's CPU less this is what the ROS side costs (messages,
    DDS, executor). Thread CPU time: another process's load does not count."""

    __slots__ = ("ns", "_t0")

    def __init__(self) -> None:
        self.ns = 0
        self._t0 = 0

    def __enter__(self) -> CoreTime:
        self._t0 = time.thread_time_ns()
        return self

    def __exit__(self, *exc: object) -> None:
        self.ns += time.thread_time_ns() - self._t0

    @property
    def us(self) -> int:
        return self.ns // 1000


class Deadline:
    """A one-shot timer on the steady clock that can be armed again: ``arm(delay_s)`` calls ``callback`` once,
    ``delay_s`` wall seconds from now, unless ``disarm()`` or another ``arm`` came first. A node waits for an
    event with it (a reply, a message it needs) instead of polling. Call it from the node's executor thread."""

    def __init__(self, node, callback: Callable[[], None]):
        from rclpy.clock import Clock, ClockType

        self._callback = callback
        self.armed = False
        self._timer = node.create_timer(1.0, self._fire, clock=Clock(clock_type=ClockType.STEADY_TIME))
        self._timer.cancel()

    def arm(self, delay_s: float) -> None:
        self._timer.cancel()
        self._timer.timer_period_ns = max(1, int(delay_s * 1e9))
        self._timer.reset()
        self.armed = True

    def disarm(self) -> None:
        if self.armed:
            self._timer.cancel()
            self.armed = False

    def _fire(self) -> None:
        self._timer.cancel()
        self.armed = False
        self._callback()


def declare_parameters(node, specs, defaults: dict | None = None) -> dict:
    """Declare every parameter of a table (``vs_interfaces.params.ParamSpec``) on ``node``, with its
    description, constraints and (for a number with both bounds finite) its ROS range, and return the values
    given at start (``defaults`` overrides a spec's default, e.g. limits read from the URDF). Ints are
    accepted for float parameters (dynamic typing; the table's checker cleans them). A value outside a ROS
    range raises ``ValueError`` naming the parameter (exit code 2 in ``run``).

    Every parameter is declared read-only: a suite node reads its parameters once, at start, so a later
    ``ros2 param set`` (a ``set_parameters`` request) is refused by rclpy itself ("Trying to set a read-only
    parameter"), not accepted and ignored."""
    from rcl_interfaces.msg import ParameterDescriptor
    from rclpy.exceptions import InvalidParameterValueException

    values = {}
    for spec in specs:
        desc = ParameterDescriptor(
            description=spec.description,
            additional_constraints=spec.constraints,
            dynamic_typing=True,
            read_only=True,
            **ros_range(spec),
        )
        default = (defaults or {}).get(spec.name, spec.default)
        try:
            values[spec.name] = node.declare_parameter(spec.name, default, desc).value
        except InvalidParameterValueException:  # the descriptor's range
            raise ValueError(f"parameter {spec.name} is outside {spec.interval()}") from None
    return values


def given_parameter_names(node) -> set[str]:
    """The names of the parameters the node was started with (``--ros-args -p`` / ``--params-file``: rclpy's
    overrides), as opposed to those that took their declared default: a preset that fills in parameters
    (vs-sim ``realistic``, ``rig``) must not overwrite a value given explicitly, even one equal to the default."""
    return set(node._parameter_overrides)  # rclpy keeps no public copy of the start-up overrides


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
    """The descriptor's ``floating_point_range`` / ``integer_range`` of a number spec with finite bounds (the
    same for every element; an exclusive bound is the range's end point, which the table's check refuses)."""
    import math

    from rcl_interfaces.msg import FloatingPointRange, IntegerRange

    lo, hi = spec.min, spec.max
    if lo is None or hi is None or spec.per_element or not (math.isfinite(lo) and math.isfinite(hi)) or spec.choices:
        return {}
    if spec.kind == "float":
        return {"floating_point_range": [FloatingPointRange(from_value=float(lo), to_value=float(hi), step=0.0)]}
    if spec.kind == "int" and lo == int(lo) and hi == int(hi):
        lo, hi = int(lo) + bool(spec.exclusive_min), int(hi) - bool(spec.exclusive_max)
        return {"integer_range": [IntegerRange(from_value=lo, to_value=hi, step=1)]}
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
    ``late_commands`` are reported under those names, any other key as an extra value), plus the node's
    ``CallbackMeter`` counts (``callbacks``, ``published``) when it is a ``SuiteNode``."""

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
        self._lock = threading.Lock()  # the recogniser's worker thread reports failures too
        self._soon = False
        self.meter: CallbackMeter | None = getattr(node, "meter", None)
        if self.meter is not None:
            self.meter.on_failure = self._callback_failed
        node.create_timer(period, self._periodic, clock=Clock(clock_type=ClockType.STEADY_TIME))

    def _callback_failed(self, exc: BaseException, where: str) -> None:
        self.failures.failed(exc, where)
        self.publish_soon()

    def counters(self) -> Counters:
        own = dict(self._counters())
        dropped, late = int(own.pop("dropped_frames", 0)), int(own.pop("late_commands", 0))
        if self.meter is not None:
            own["callbacks"] = self.meter.total
            own["published"] = self.meter.published
        core = getattr(self.node, "core_time", None)
        if isinstance(core, CoreTime):
            own["core_cpu_us"] = core.us
        ru = resource.getrusage(resource.RUSAGE_SELF)  # every thread of the process: DDS's too
        own["process_cpu_us"] = int((ru.ru_utime + ru.ru_stime) * 1e6)
        return Counters(dict(self.bad.counts), self.failures.snapshot(), dropped, late, own)

    def report(self) -> Report:
        return self.monitor.report(time.monotonic(), self.counters())

    def publish(self) -> None:
        from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

        with self._lock:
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
        """Report now (after a failure: a test or an operator sees it at once), or with the next periodic report
        when one went out less than ``DIAGNOSTICS_MIN_GAP_S`` ago. Any thread."""
        with self._lock:
            due = time.monotonic() - self._last_publish >= DIAGNOSTICS_MIN_GAP_S
            self._soon = not due
        if due:
            self.publish()

    def _periodic(self) -> None:
        self.publish()

    def inject_faults(self) -> None:
        """``fault_inject_raise:=<topic>``: make that subscription's callback raise (tests only)."""
        topic = self.fault_topic
        if not topic:
            return
        from rclpy.time_source import TimeSource

        def own(sub) -> bool:  # the node's own subscriptions (not rclpy's time source, which also listens to /clock)
            return not isinstance(getattr(inspect.unwrap(sub.callback), "__self__", None), TimeSource)

        subs = [s for s in self.node.subscriptions if s.topic_name == topic and own(s)]
        if not subs:
            names = sorted({s.topic_name for s in self.node.subscriptions})
            raise ValueError(
                f"parameter 'fault_inject_raise': {self.node.get_name()} subscribes to no topic "
                f"{topic!r} (its subscriptions: {names})"
            )
        for sub in subs:

            def raising(msg, _topic=topic):
                raise RuntimeError(f"fault injected by fault_inject_raise:={_topic}")

            mc = _metered_behind(sub.callback)
            if mc is not None:
                mc.target = raising
            else:
                sub.callback = raising
        self.node.get_logger().warning(
            f"FAULT INJECTION: every message on {topic} makes its callback raise (fault_inject_raise)"
        )


class TrustedClock:
    """A node's one reader of /clock, and its "now" that only a plausible /clock moves
    (``vs_interfaces.plausibility.ClockGuard``).

    With ``use_sim_time`` rclpy's time source has subscribed to /clock (best effort, depth 1); this takes that
    subscription's place with a reliable one (``qos("clock")``) and passes each message through the guard: an
    implausible one (negative, nanosec >= 1e9, a jump beyond ``MAX_CLOCK_JUMP_NS``) is rejected as ``clock``
    (``bad``: one throttled line, counted on /diagnostics) and reaches neither the node's clock nor
    ``on_clock``; a plausible one goes on to rclpy's time source (``node.get_clock()``, sim-time timers) and then
    to ``on_clock(msg)``. Read :meth:`now_ns` wherever a stamp is compared with "now". Without sim time it is the
    node's own (system) clock and nothing is subscribed. (rclpy's time source keeps its own subscription only
    until this replaces it: ``use_sim_time`` is read at start.)"""

    def __init__(self, node, bad: BadInput, on_clock: Callable[[object], None] | None = None):
        from rclpy.time_source import TimeSource
        from rosgraph_msgs.msg import Clock

        from .contract import TOPICS, qos
        from .plausibility import ClockGuard

        self.node, self.bad, self.on_clock = node, bad, on_clock
        self.sim_time = bool(node.get_parameter("use_sim_time").value)
        self.guard = ClockGuard()
        self._time_source = None
        if not self.sim_time:
            return
        for sub in list(node.subscriptions):
            owner = getattr(inspect.unwrap(sub.callback), "__self__", None)
            if sub.topic_name == TOPICS.clock and isinstance(owner, TimeSource):
                self._time_source = owner
                node.destroy_subscription(sub)
        node.create_subscription(Clock, TOPICS.clock, self._on_clock, qos("clock"))

    def _on_clock(self, msg) -> None:
        from .contract import TOPICS

        try:
            self.guard.accept(msg.clock.sec, msg.clock.nanosec)
        except ValueError as exc:
            self.bad.reject("clock", f"{TOPICS.clock} ignored: {exc}")
            return
        if self._time_source is not None:
            self._time_source.clock_callback(msg)
        if self.on_clock is not None:
            self.on_clock(msg)

    def now_ns(self) -> int:
        return self.guard.now_ns if self.sim_time else self.node.get_clock().now().nanoseconds
