"""``vs-bag``: the part of ``ros2 bag`` that users of the suite need (rosbag2 is not on PyPI).

    vs-bag info FILE.mcap                               topics, types, counts, duration (as ros2 bag info)
    vs-bag play FILE.mcap [--rate R] [--topics T ...] [--clock HZ] [--delay S] [--wait-for-subscribers S]
                          [--linger S] [--ack-timeout S]

``play`` republishes the recorded messages on the graph, byte for byte (serialized CDR, never re-encoded),
with the recording's timing (log time; ``--rate`` scales it), each topic with its recorded type; topics the
recorder marked transient local (/tf_static, /robot_description) are republished latched. The recorded
``/clock`` (the sim time every stamp refers to) is replayed like any topic, so nodes with use_sim_time follow
it; ``--clock HZ`` instead publishes the recording's own time as /clock at HZ (what ``ros2 bag play --clock``
does), without the recorded one. ``--wait-for-subscribers S`` holds the start until every topic has a matched
subscriber (at most S seconds), for replaying into a node under test. At the end it waits until every matched
subscriber has acknowledged every sample (at most ``--ack-timeout`` seconds; a busy recorder may lag), then
stays ``--linger`` seconds. The graph is chosen as for any node
(``ROS_DOMAIN_ID``, ``ROS_AUTOMATIC_DISCOVERY_RANGE``).
"""

from __future__ import annotations

import argparse
import sys
import time

from vs_interfaces.contract import TOPICS
from vs_interfaces.runtime import prepare_environment

from .bag_core import format_info, play_schedule, read_info
from .interrupt import StopRequest
from .msgtypes import get_message


def _play(a) -> int:
    info, items = play_schedule(a.file, set(a.topics) if a.topics else None)
    if a.clock > 0:
        items = [i for i in items if i.topic != TOPICS.clock]
    used = sorted({i.topic for i in items})
    prepare_environment()
    import rclpy
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
    from rclpy.signals import SignalHandlerOptions
    from rosgraph_msgs.msg import Clock

    rclpy.init(args=["vs-bag"], signal_handler_options=SignalHandlerOptions.NO)
    stop = StopRequest()  # Ctrl-C ends the play between two spin_once, never inside rclpy (vs_bringup/interrupt.py)
    stop.install()
    stop.armed = True
    node = rclpy.create_node("vs_bag_player")
    pubs = {}
    try:
        for topic in used:
            t = info.topics[topic]
            latched = t.latched
            depth = max(1, t.count) if latched else 1000
            qos = QoSProfile(
                history=HistoryPolicy.KEEP_LAST,
                depth=depth,
                reliability=ReliabilityPolicy.RELIABLE,
                durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE,
            )
            pubs[topic] = node.create_publisher(get_message(t.type_name), topic, qos)
        clock_pub = node.create_publisher(Clock, TOPICS.clock, QoSProfile(depth=200)) if a.clock > 0 else None
        if a.wait_for_subscribers > 0:
            end = time.monotonic() + a.wait_for_subscribers
            while time.monotonic() < end and not all(p.get_subscription_count() > 0 for p in pubs.values()):
                stop.spin_once(node, timeout_sec=0.05)
            missing = [t for t, p in pubs.items() if p.get_subscription_count() == 0]
            if missing:
                print(
                    f"vs-bag: no subscriber after {a.wait_for_subscribers:g} s on {missing}; playing anyway",
                    file=sys.stderr,
                )
        if a.delay > 0:
            time.sleep(a.delay)
            stop.check()
        print(
            f"vs-bag: playing {len(items)} messages on {len(used)} topics from {a.file} "
            f"({info.duration_s / a.rate:.2f} s at rate {a.rate:g})",
            flush=True,
        )
        start = time.monotonic()
        next_clock = 0.0
        for item in items:
            due = start + item.offset_ns * 1e-9 / a.rate
            while True:
                now = time.monotonic()
                if clock_pub is not None and now >= start + next_clock:
                    bag_ns = (info.start_ns or 0) + int((now - start) * a.rate * 1e9)
                    msg = Clock()
                    msg.clock.sec, msg.clock.nanosec = divmod(bag_ns, 1_000_000_000)
                    clock_pub.publish(msg)
                    next_clock += 1.0 / a.clock
                if now >= due:
                    break
                wake = due if clock_pub is None else min(due, start + next_clock)
                time.sleep(max(0.0, min(0.05, wake - now)))
                stop.check()
            pubs[item.topic].publish(item.data)
        # let reliable deliveries finish: every matched reader has acknowledged every sample (a busy
        # subscriber may still be taking them; destroying the writer before that loses them), bounded
        from rclpy.duration import Duration

        ack_end = time.monotonic() + a.ack_timeout
        unacked = [
            t
            for t, p in pubs.items()
            if not p.wait_for_all_acked(Duration(nanoseconds=int(max(0.0, ack_end - time.monotonic()) * 1e9)))
        ]
        if unacked:
            print(
                f"vs-bag: not every sample acknowledged within --ack-timeout {a.ack_timeout:g} s on {unacked}",
                file=sys.stderr,
            )
        # keep latched topics available
        end = time.monotonic() + a.linger
        while time.monotonic() < end:
            stop.spin_once(node, timeout_sec=0.05)
        print(f"vs-bag: played {len(items)} messages in {time.monotonic() - start:.2f} s", flush=True)
    except KeyboardInterrupt:
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="vs-bag", description=__doc__.split("\n\n")[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    p = sub.add_parser("info", help="topics, types, counts, duration")
    p.add_argument("file")
    p = sub.add_parser("play", help="republish a recording with its timing")
    p.add_argument("file")
    p.add_argument("--rate", type=float, default=1.0, help="time scale (2 = twice as fast)")
    p.add_argument("--topics", nargs="+", help="only these topics")
    p.add_argument(
        "--clock",
        type=float,
        default=0.0,
        help="publish the recording's time on /clock at this rate [Hz] instead of the recorded /clock",
    )
    p.add_argument("--delay", type=float, default=0.0, help="wait this long before playing [s]")
    p.add_argument(
        "--wait-for-subscribers",
        type=float,
        default=0.0,
        metavar="S",
        help="wait up to S seconds until every topic has a subscriber",
    )
    p.add_argument("--linger", type=float, default=1.0, help="stay on the graph this long after the last message [s]")
    ack_help = "wait at most this long for every subscriber to acknowledge every (reliable) sample [s]"
    p.add_argument("--ack-timeout", type=float, default=30.0, help=ack_help)
    a = ap.parse_args(argv)
    try:
        if a.cmd == "info":
            print(format_info(read_info(a.file)))
            return 0
        if a.rate <= 0 or a.clock < 0 or a.ack_timeout < 0:
            print("vs-bag: --rate must be > 0, --clock and --ack-timeout >= 0", file=sys.stderr)
            return 2
        return _play(a)
    except (FileNotFoundError, ValueError) as exc:
        print(f"vs-bag: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
