"""``vs-topic``: the part of ``ros2 topic`` that users of the suite need (the ros2 CLI is not on PyPI).

    vs-topic list [--wait S]                       topics and types seen on the graph
    vs-topic echo TOPIC [--count N] [--type T]     print messages (type found from the graph)
    vs-topic hz TOPIC [--window S] [--type T]      message rate
    vs-topic pub TOPIC TYPE [YAML] [--rate HZ] [--count N]   publish a message built from YAML fields
    vs-topic info TOPIC [--wait S]                 type, publishers and subscribers with their QoS (ros2 topic info -v)
    vs-topic bw TOPIC [--window S] [--count N]     bandwidth of the serialized messages

The graph is chosen as for any node: ``ROS_DOMAIN_ID``, ``ROS_AUTOMATIC_DISCOVERY_RANGE``.
"""

from __future__ import annotations

import argparse
import json
import sys
import time

import yaml

from vs_interfaces.runtime import prepare_environment

from .interrupt import StopRequest
from .msgtypes import get_message, to_dict


def _fill(msg, data: dict, path: str = ""):
    fields = msg.get_fields_and_field_types()
    for key, value in (data or {}).items():
        if key not in fields:
            raise ValueError(f"{type(msg).__name__} has no field {path + key!r}; fields: {sorted(fields)}")
        cur = getattr(msg, key)
        if hasattr(cur, "get_fields_and_field_types"):
            _fill(cur, value, f"{path}{key}.")
        else:
            setattr(msg, key, value)
    return msg


def _resolve_type(node, stop: StopRequest, topic: str, given: str | None, wait: float):
    if given:
        return get_message(given)
    end = time.monotonic() + wait
    while time.monotonic() < end:
        for name, types in node.get_topic_names_and_types():
            if name == topic and types:
                return get_message(types[0])
        stop.spin_once(node, timeout_sec=0.1)
    raise SystemExit(f"vs-topic: topic {topic} not seen on domain within {wait:.0f} s; pass --type")


def _measure(node, stop: StopRequest, a, callback, *, raw: bool) -> None:
    """The subscription of ``hz`` and ``bw``: best effort (so it never slows a publisher), depth 50."""
    from rclpy.qos import QoSProfile, ReliabilityPolicy

    cls = _resolve_type(node, stop, a.topic, a.type, 10.0)
    qos = QoSProfile(depth=50, reliability=ReliabilityPolicy.BEST_EFFORT)
    node.create_subscription(cls, a.topic, callback, qos, raw=raw)


def _size(n: float) -> str:
    for unit, scale in (("MB", 1e6), ("KB", 1e3)):
        if n >= scale:
            return f"{n / scale:.2f} {unit}"
    return f"{n:.0f} B"


def format_bandwidth(topic: str, sizes: list[int], seconds: float) -> str:
    """One ``ros2 topic bw`` line: bytes per second over the window, mean/min/max message size."""
    if not sizes:
        return f"{topic}: no messages in {seconds:.1f} s"
    return (
        f"{topic}: {_size(sum(sizes) / seconds)}/s from {len(sizes)} messages; "
        f"mean {_size(sum(sizes) / len(sizes))}, min {_size(min(sizes))}, max {_size(max(sizes))}"
    )


def format_endpoint(e) -> str:
    """One endpoint of ``ros2 topic info -v``: node, type, and the QoS that matters for matching."""
    q = e.qos_profile

    def name(policy) -> str:
        return getattr(policy, "name", str(policy)).upper()

    def duration(d) -> str:
        return "Infinite" if d.nanoseconds >= 2**63 - 1 else f"{d.nanoseconds} nanoseconds"

    # DDS discovery does not carry a remote endpoint's history and depth (ros2 prints UNKNOWN too)
    return (
        f"  Node name: {e.node_name}\n  Node namespace: {e.node_namespace}\n  Topic type: {e.topic_type}\n"
        f"  QoS profile:\n    Reliability: {name(q.reliability)}\n    History (Depth): {name(q.history)} "
        f"({q.depth})\n    Durability: {name(q.durability)}\n    Lifespan: {duration(q.lifespan)}\n"
        f"    Deadline: {duration(q.deadline)}\n    Liveliness: {name(q.liveliness)}"
    )


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    ros_args = []
    if "--ros-args" in argv:
        i = argv.index("--ros-args")
        argv, ros_args = argv[:i], argv[i:]
    ap = argparse.ArgumentParser(prog="vs-topic", description=__doc__.split("\n\n")[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    p = sub.add_parser("list")
    p.add_argument("--wait", type=float, default=2.0)
    p = sub.add_parser("echo")
    p.add_argument("topic")
    p.add_argument("--type")
    p.add_argument("--count", type=int, default=0)
    p.add_argument("--best-effort", action="store_true")
    p = sub.add_parser("hz")
    p.add_argument("topic")
    p.add_argument("--type")
    p.add_argument("--window", type=float, default=5.0)
    p = sub.add_parser("pub")
    p.add_argument("topic")
    p.add_argument("type")
    p.add_argument("fields", nargs="?", default="{}")
    p.add_argument("--rate", type=float, default=1.0)
    p.add_argument("--count", type=int, default=0, help="0 = until interrupted")
    p = sub.add_parser("info")
    p.add_argument("topic")
    p.add_argument("--wait", type=float, default=2.0)
    p = sub.add_parser("bw")
    p.add_argument("topic")
    p.add_argument("--type")
    p.add_argument("--window", type=float, default=5.0)
    p.add_argument("--count", type=int, default=0, help="windows to print; 0 = until interrupted")
    a = ap.parse_args(argv)

    prepare_environment()
    import rclpy
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from rclpy.signals import SignalHandlerOptions

    rclpy.init(args=["vs-topic"] + ros_args, signal_handler_options=SignalHandlerOptions.NO)
    stop = StopRequest()  # Ctrl-C ends a loop between two spin_once, never inside rclpy (vs_bringup/interrupt.py)
    stop.install()
    stop.armed = True
    node = rclpy.create_node("vs_topic")
    try:
        if a.cmd == "list":
            end = time.monotonic() + a.wait
            while time.monotonic() < end:
                stop.spin_once(node, timeout_sec=0.1)
            for name, types in sorted(node.get_topic_names_and_types()):
                print(f"{name} [{', '.join(types)}]")
        elif a.cmd == "echo":
            cls = _resolve_type(node, stop, a.topic, a.type, 10.0)
            n = [0]
            rel = ReliabilityPolicy.BEST_EFFORT if a.best_effort else ReliabilityPolicy.RELIABLE

            def cb(msg):
                n[0] += 1
                print(json.dumps(to_dict(msg), default=str))
                print("---", flush=True)

            node.create_subscription(cls, a.topic, cb, QoSProfile(depth=10, reliability=rel))
            while rclpy.ok() and (a.count == 0 or n[0] < a.count):
                stop.spin_once(node, timeout_sec=0.1)
        elif a.cmd == "hz":
            stamps: list[float] = []
            _measure(node, stop, a, lambda m: stamps.append(time.monotonic()), raw=False)
            while rclpy.ok():
                end = time.monotonic() + a.window
                stamps.clear()
                while time.monotonic() < end:
                    stop.spin_once(node, timeout_sec=0.05)
                rate = (len(stamps) - 1) / (stamps[-1] - stamps[0]) if len(stamps) > 1 else 0.0
                print(f"{a.topic}: {rate:.2f} Hz over {len(stamps)} messages", flush=True)
        elif a.cmd == "info":
            end = time.monotonic() + a.wait
            while time.monotonic() < end:
                stop.spin_once(node, timeout_sec=0.1)
            pubs = [p for p in node.get_publishers_info_by_topic(a.topic) if p.node_name != "vs_topic"]
            subs = [s for s in node.get_subscriptions_info_by_topic(a.topic) if s.node_name != "vs_topic"]
            types = sorted({e.topic_type for e in pubs + subs})
            print(f"Type: {', '.join(types) or '(topic not seen)'}")
            for title, ends in (("Publisher", pubs), ("Subscription", subs)):
                print(f"\n{title} count: {len(ends)}")
                for e in ends:
                    print(format_endpoint(e))
        elif a.cmd == "bw":
            sizes: list[int] = []
            _measure(node, stop, a, lambda m: sizes.append(len(m)), raw=True)
            windows = 0
            while rclpy.ok() and (a.count == 0 or windows < a.count):
                sizes.clear()
                t0 = time.monotonic()
                while time.monotonic() - t0 < a.window:
                    stop.spin_once(node, timeout_sec=0.05)
                print(format_bandwidth(a.topic, sizes, time.monotonic() - t0), flush=True)
                windows += 1
        elif a.cmd == "pub":
            cls = get_message(a.type)
            msg = _fill(cls(), yaml.safe_load(a.fields) or {})
            pub = node.create_publisher(cls, a.topic, QoSProfile(depth=10))
            sent = 0
            period = 1.0 / a.rate if a.rate > 0 else 1.0
            while rclpy.ok() and (a.count == 0 or sent < a.count):
                pub.publish(msg)
                sent += 1
                end = time.monotonic() + period
                while time.monotonic() < end:
                    stop.spin_once(node, timeout_sec=max(0.0, end - time.monotonic()))
    except KeyboardInterrupt:
        pass
    except ValueError as exc:
        print(f"vs-topic: {exc}", file=sys.stderr)
        return 2
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
