"""A measuring harness for benchmarks (not part of the suite): with ``VS_BENCH_COUNTERS=<file>`` in the environment
and this directory on ``PYTHONPATH``, every Python process that creates rclpy nodes counts, through rclpy's own
Node and Publisher classes, each subscription, timer and service callback it runs and each message it publishes,
and appends ``{"t_ns", "pid", "argv0", "callbacks", "published", "cpu_s"}`` to the file every
``VS_BENCH_COUNTERS_PERIOD`` seconds (``callbacks`` is ``received`` -- subscription callbacks, one per message
taken -- plus ``timers`` and ``services``) (default 0.5; wall clock, time.time_ns: the clock of MCAP log times) and at
exit. It measures any version of the suite alike (benchmarks/bench_goals.py runs a baseline commit under it).
"""

import os

_OUT = os.environ.get("VS_BENCH_COUNTERS")


def _install(path: str) -> None:
    import atexit
    import inspect
    import json
    import resource
    import sys
    import threading
    import time

    import rclpy.node
    import rclpy.publisher

    counts = {"callbacks": 0, "received": 0, "timers": 0, "services": 0, "published": 0}
    lock = threading.Lock()

    class Counted:
        """A callback, counted; it shows the wrapped callback's signature (rclpy decides from it what to pass)."""

        def __init__(self, fn, kind: str):
            self.fn, self.kind = fn, kind
            self.__wrapped__ = fn  # what inspect.unwrap finds behind it
            try:
                self.__signature__ = inspect.signature(fn)
            except (TypeError, ValueError):
                pass

        def __call__(self, *args):
            counts["callbacks"] += 1
            counts[self.kind] += 1
            return self.fn(*args)

    node_cls = rclpy.node.Node
    create_subscription, create_timer = node_cls.create_subscription, node_cls.create_timer
    create_service, publish = node_cls.create_service, rclpy.publisher.Publisher.publish

    def counted_subscription(self, msg_type, topic, callback, qos_profile, **kw):
        return create_subscription(self, msg_type, topic, Counted(callback, "received"), qos_profile, **kw)

    def counted_timer(self, period, callback, *args, **kw):
        return create_timer(self, period, Counted(callback, "timers"), *args, **kw)

    def counted_service(self, srv_type, name, callback, **kw):
        return create_service(self, srv_type, name, Counted(callback, "services"), **kw)

    def counted_publish(self, msg):
        counts["published"] += 1
        return publish(self, msg)

    node_cls.create_subscription = counted_subscription
    node_cls.create_timer = counted_timer
    node_cls.create_service = counted_service
    rclpy.publisher.Publisher.publish = counted_publish
    argv0 = os.path.basename(sys.argv[0]) if sys.argv and sys.argv[0] else "python"
    period = float(os.environ.get("VS_BENCH_COUNTERS_PERIOD", "0.5"))

    def dump() -> None:
        ru = resource.getrusage(resource.RUSAGE_SELF)
        row = {"t_ns": time.time_ns(), "pid": os.getpid(), "argv0": argv0, **counts, "cpu_s": ru.ru_utime + ru.ru_stime}
        with lock, open(path, "a", encoding="utf-8") as f:
            f.write(json.dumps(row) + "\n")

    def loop() -> None:
        while True:
            time.sleep(period)
            dump()

    threading.Thread(target=loop, name="vs_bench_counters", daemon=True).start()
    atexit.register(dump)


if _OUT:
    try:
        _install(_OUT)
    except ImportError:  # a Python without rclpy (a build step): nothing to count
        pass
