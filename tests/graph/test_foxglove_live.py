"""vs-foxglove serves the graph's topics over the Foxglove WebSocket protocol: a plain WebSocket client (the
``websockets`` package, not the SDK) subscribes to a topic and decodes, from the advertised ros2msg schema, the
same messages the graph published; latched topics reach a late client; the server listens on loopback only by
default, advertises no capability and ignores a client's attempt to publish."""

import json
import re
import shutil
import subprocess
import time

import numpy as np
import psutil
import pytest
from geometry_msgs.msg import PoseStamped
from mcap.records import Schema
from mcap_ros2.decoder import DecoderFactory
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import String

from vs_interfaces.contract import TOPICS

pytestmark = [pytest.mark.graph]

websockets_sync = pytest.importorskip("websockets.sync.client")
SUBPROTOCOL = "foxglove.sdk.v1"  # what foxglove-sdk 0.30 speaks (the successor of foxglove.websocket.v1)


def _start(g, params=None):
    node = g.start_node("vs-foxglove", {"port": 0, **(params or {})})
    found = {}

    def up():
        m = re.search(r"ws://([0-9.]+):(\d+)", node.log_path.read_text(errors="replace"))
        if m:
            found["host"], found["port"] = m.group(1), int(m.group(2))
        return bool(found)

    g.spin_until(up, timeout=90, what="vs-foxglove to log its address")
    return node, found["host"], found["port"]


class Client:
    def __init__(self, url):
        self.ws = websockets_sync.connect(url, subprotocols=[SUBPROTOCOL], open_timeout=30)
        self.channels = {}
        self.info = None
        self.status = []

    def _handle(self, msg):
        if isinstance(msg, bytes):
            return msg
        m = json.loads(msg)
        if m["op"] == "serverInfo":
            self.info = m
        elif m["op"] == "advertise":
            for ch in m["channels"]:
                self.channels[ch["topic"]] = ch
        elif m["op"] == "status":
            self.status.append(m)
        return None

    def pump_until(self, pred, timeout=30.0):
        end = time.monotonic() + timeout
        out = []
        while not pred(out):
            left = end - time.monotonic()
            if left <= 0:
                raise AssertionError("timed out on the WebSocket")
            try:
                b = self._handle(self.ws.recv(timeout=min(left, 1.0)))
            except TimeoutError:
                continue
            if b is not None:
                out.append(b)
        return out

    def subscribe(self, topic, sub_id):
        self.pump_until(lambda _o: topic in self.channels)
        self.ws.send(
            json.dumps({"op": "subscribe", "subscriptions": [{"id": sub_id, "channelId": self.channels[topic]["id"]}]})
        )

    def decoder(self, topic):
        ch = self.channels[topic]
        assert ch["encoding"] == "cdr" and ch["schemaEncoding"] == "ros2msg"
        schema = Schema(id=1, name=ch["schemaName"], encoding="ros2msg", data=ch["schema"].encode())
        return DecoderFactory().decoder_for("cdr", schema)


@pytest.fixture(scope="class")
def default_bridge(shared_ros_graph):
    """vs-foxglove with its defaults (any free port), one process for the tests that connect to it or look at it."""
    return (shared_ros_graph, *_start(shared_ros_graph))


class TestDefaultBridge:
    def test_client_decodes_what_the_graph_published(self, default_bridge):
        g, node, host, port = default_bridge
        assert host == "127.0.0.1"
        pub = g.publisher(TOPICS.servo_goal, PoseStamped, "state")
        latched = g.node.create_publisher(
            String,
            TOPICS.robot_description,
            QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL),
        )
        latched.publish(String(data="<robot name='x'/>"))
        g.spin_until(lambda: pub.get_subscription_count() >= 1, timeout=60, what="vs-foxglove to subscribe")
        c = Client(f"ws://127.0.0.1:{port}")
        c.pump_until(lambda _o: c.info is not None and TOPICS.servo_goal in c.channels)
        assert c.info["capabilities"] == [] or not set(c.info["capabilities"]) & {
            "clientPublish",
            "parameters",
            "parametersSubscribe",
            "services",
        }
        c.subscribe(TOPICS.servo_goal, 7)
        c.subscribe(TOPICS.robot_description, 8)
        sent = {}
        got = {}
        dec = c.decoder(TOPICS.servo_goal)
        k = 0
        end = time.monotonic() + 60
        while len([k for k in got if k != "desc"]) < 5 and time.monotonic() < end:
            k += 1
            m = PoseStamped()
            m.header.frame_id = "camera"
            m.header.stamp.sec = k
            m.pose.position.z = 0.5 + 0.01 * k
            m.pose.orientation.w = 1.0
            pub.publish(m)
            sent[k] = m
            g.spin_for(0.1)
            try:
                frames = c.pump_until(lambda o: len(o) >= 1, timeout=0.5)
            except AssertionError:
                continue
            for b in frames:
                assert b[0] == 0x01  # MessageData
                sub_id = int.from_bytes(b[1:5], "little")
                if sub_id == 7:
                    msg = dec(b[13:])
                    got[msg.header.stamp.sec] = msg
                elif sub_id == 8:
                    got_desc = c.decoder(TOPICS.robot_description)(b[13:])
                    assert got_desc.data == "<robot name='x'/>"
                    got["desc"] = True
        assert len([k for k in got if k != "desc"]) >= 5, f"decoded {len(got)} messages"
        for k, msg in got.items():
            if k == "desc":
                continue
            assert msg.header.frame_id == "camera"
            assert np.isclose(msg.pose.position.z, sent[k].pose.position.z)
        # a late client still gets the latched description
        late = Client(f"ws://127.0.0.1:{port}")
        late.subscribe(TOPICS.robot_description, 1)
        frames = late.pump_until(lambda o: len(o) >= 1, timeout=30)
        assert late.decoder(TOPICS.robot_description)(frames[0][13:]).data == "<robot name='x'/>"
        # a client cannot publish: the advertise is refused and nothing appears on the graph
        late.ws.send(
            json.dumps(
                {
                    "op": "advertise",
                    "channels": [
                        {"id": 1, "topic": "/injected", "encoding": "cdr", "schemaName": "std_msgs/msg/String"}
                    ],
                }
            )
        )
        late.ws.send(b"\x01" + (1).to_bytes(4, "little") + b"\x00\x01\x00\x00\x02\x00\x00\x00x\x00")
        g.spin_for(3.0)
        assert "/injected" not in dict(g.node.get_topic_names_and_types())
        c.ws.close()
        late.ws.close()

    def test_default_listens_on_loopback_only(self, default_bridge):
        """The listening socket is bound to 127.0.0.1 (not 0.0.0.0): no other address of this machine accepts."""
        _g, node, host, port = default_bridge
        listening = [
            c
            for c in psutil.Process(node.proc.pid).net_connections(kind="inet")
            if c.status == psutil.CONN_LISTEN and c.laddr.port == port
        ]
        assert listening and all(c.laddr.ip == "127.0.0.1" for c in listening)


NS = "vsfoxtest"
HOST_IP, NS_IP = "10.213.77.1", "10.213.77.2"  # a veth pair made by the test, inside this machine


@pytest.fixture
def netns():
    if shutil.which("ip") is None:
        pytest.skip("iproute2 not installed")

    def ip(*a, check=True):
        return subprocess.run(["ip", *a], capture_output=True, text=True, check=check)

    ip("netns", "del", NS, check=False)
    ip("link", "del", "vsfox0", check=False)
    r = ip("netns", "add", NS, check=False)
    if r.returncode != 0:
        pytest.skip(f"cannot create a network namespace here: {r.stderr.strip()}")
    try:
        ip("link", "add", "vsfox0", "type", "veth", "peer", "name", "vsfox1")
        ip("link", "set", "vsfox1", "netns", NS)
        ip("addr", "add", f"{HOST_IP}/24", "dev", "vsfox0")
        ip("link", "set", "vsfox0", "up")
        ip("netns", "exec", NS, "ip", "addr", "add", f"{NS_IP}/24", "dev", "vsfox1")
        ip("netns", "exec", NS, "ip", "link", "set", "vsfox1", "up")
        yield
    finally:
        ip("link", "del", "vsfox0", check=False)
        ip("netns", "del", NS, check=False)


def _connect_from_ns(port) -> int:
    """Open a TCP connection from inside the namespace to this machine's veth address; 0 = connected."""
    code = f"import socket,sys\ns=socket.socket();s.settimeout(5)\nsys.exit(s.connect_ex(('{HOST_IP}', {port})))"
    return subprocess.run(["ip", "netns", "exec", NS, "python3", "-c", code], timeout=30).returncode


def test_default_refuses_a_connection_from_another_host(ros_graph_factory, netns):
    g = ros_graph_factory()
    _node, _host, port = _start(g)
    assert _connect_from_ns(port) != 0  # refused: nothing listens on the veth address
    g2 = ros_graph_factory()
    _node2, host2, port2 = _start(g2, {"host": HOST_IP})  # explicitly enabled: the same client connects
    assert host2 == HOST_IP
    assert _connect_from_ns(port2) == 0
