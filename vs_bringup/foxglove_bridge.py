"""``vs-foxglove``: the graph's topics, live, over the Foxglove WebSocket protocol (foxglove-sdk).

Every topic of the suite's contract (or the ``topics`` given, plus any further topic the graph shows when
``discover`` is on) becomes one WebSocket channel with the ROS 2 encodings the Foxglove app's ROS panels read:
schema encoding ``ros2msg`` (the full ``.msg`` definition with its dependencies, as the recorder writes it) and
message encoding ``cdr`` (the serialized message exactly as received, never re-encoded). Latched topics
(/tf_static, /robot_description) are subscribed transient local and their last message is sent again every second,
so a client connecting late still gets them.

Safety: the server binds to ``host`` (default 127.0.0.1: only this machine can connect; set ``host:=0.0.0.0``
deliberately to serve other machines) and advertises no capability: clients can subscribe to topics, and
nothing else -- no client publishing, no parameters, no services.

Parameters: ``host``, ``port`` (8765, Foxglove's default; 0 = any free port, logged), ``topics`` (empty = the
suite's topics), ``discover`` (also forward topics that appear on the graph later), ``images`` (forward the
image topics; off saves bandwidth).
"""

from __future__ import annotations

import ipaddress

from rcl_interfaces.msg import ParameterDescriptor
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from vs_interfaces.contract import IMAGE_TOPICS, LATCHED_TOPICS, TOPIC_TYPES
from vs_interfaces.mcap_core import ros2msg_definition
from vs_interfaces.ros_main import SuiteNode, run

from .msgtypes import get_message

NODE_NAME = "vs_foxglove"
LATCHED_REPEAT_S = 1.0


def check_host(host: str) -> str:
    try:
        ipaddress.ip_address(host)
    except ValueError:
        if host != "localhost":
            raise ValueError(f"parameter 'host' must be an IP address or localhost, got {host!r}") from None
    return host


class FoxgloveNode(SuiteNode):
    def __init__(self):
        super().__init__(NODE_NAME)
        d = self.declare_parameter
        host = check_host(
            d(
                "host",
                "127.0.0.1",
                ParameterDescriptor(description="address to listen on (127.0.0.1: this machine only)"),
            ).value
        )
        port = d("port", 8765, ParameterDescriptor(description="TCP port (0 = any free port)")).value
        topics = [
            t
            for t in d(
                "topics", [""], ParameterDescriptor(description="topics to forward; empty = the suite's topics")
            ).value
            if t
        ]
        self._discover = d(
            "discover", True, ParameterDescriptor(description="also forward topics that appear on the graph later")
        ).value
        self._images = d("images", True, ParameterDescriptor(description="forward the image topics")).value
        if not 0 <= port <= 65535:
            raise ValueError(f"parameter 'port' must be in [0, 65535], got {port}")
        import foxglove

        self._fg = foxglove
        # no capabilities: clients may subscribe, and cannot publish, set parameters or call services
        self.server = foxglove.start_server(
            name="vs-suite", host=host, port=port, capabilities=[], supported_encodings=["cdr"]
        )
        self._channels: dict[str, object] = {}
        self._subs = []
        self._refused: set[str] = set()
        self._wanted = set(topics) if topics else set(TOPIC_TYPES)
        for t in sorted(self._wanted):
            if t in TOPIC_TYPES:
                self._forward(t, TOPIC_TYPES[t])
        self._latched: dict[str, tuple] = {}  # latched topic -> (channel, last message)
        self.create_timer(1.0, self._discover_topics)
        # a WebSocket client that subscribes later still gets the latched topics (/tf_static, the descriptions):
        # their last message is sent again every second (the SDK keeps no history for late subscribers)
        self.create_timer(LATCHED_REPEAT_S, self._repeat_latched)
        self.get_logger().info(
            f"Foxglove WebSocket server on ws://{host}:{self.server.port} "
            f"({len(self._channels)} topics; subscribe only)"
        )

    def _forward(self, topic: str, type_name: str) -> None:
        if topic in self._channels or topic in self._refused or (not self._images and topic in IMAGE_TOPICS):
            return
        try:
            cls = get_message(type_name)
            schema = self._fg.Schema(name=type_name, encoding="ros2msg", data=ros2msg_definition(type_name).encode())
        except (ValueError, FileNotFoundError) as exc:
            self._refused.add(topic)
            self.get_logger().warning(f"{topic} not forwarded: {exc}")
            return
        channel = self._fg.Channel(topic, schema=schema, message_encoding="cdr")
        self._channels[topic] = channel
        latched = topic in LATCHED_TOPICS
        qos = QoSProfile(
            history=HistoryPolicy.KEEP_LAST,
            depth=10 if latched else 50,
            reliability=ReliabilityPolicy.RELIABLE,
            durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE,
        )

        def cb(data, info, channel=channel, topic=topic, latched=latched):
            if latched:
                self._latched[topic] = (channel, bytes(data))
            channel.log(bytes(data), log_time=info["received_timestamp"])

        self._subs.append(self.create_subscription(cls, topic, cb, qos, raw=True))

    def _repeat_latched(self) -> None:
        for channel, data in list(self._latched.values()):
            channel.log(data)

    def _discover_topics(self) -> None:
        if not self._discover:
            return
        for name, types in self.get_topic_names_and_types():
            if types and name not in self._channels and (name in self._wanted or not self._wanted_explicit()):
                self._forward(name, types[0])

    def _wanted_explicit(self) -> bool:
        return self._wanted != set(TOPIC_TYPES)

    def close(self) -> None:
        self.server.stop()


def main(args=None) -> int:
    return run(FoxgloveNode, args, sim_time=False)


if __name__ == "__main__":
    raise SystemExit(main())
