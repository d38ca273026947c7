"""Who can reach the graph (issue #17, item 7).

The Fast DDS of the PyPI wheels has no DDS-Security: whoever discovers the graph can publish a joint command.
The defaults keep strangers out: vs-run and the harness lease their own ROS_DOMAIN_ID and discover on
localhost only, and a node started by hand discovers on localhost only too (``vs_interfaces.runtime``) unless
the user opts in (``ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET`` or ``ROS_STATIC_PEERS``).

* a participant on another domain id sees none of the graph's topics (and one on the same domain does: the
  check can fail);
* a node started by hand in one network namespace, with the default environment (the shipped profile: UDP
  on the loopback interface only), is not seen from a second namespace on the same link and domain, even by a
  participant that asks for it (SUBNET + the first one as its static peer); the range LOCALHOST alone does
  not keep it out (the same node with the UDP profile is answered), and once the node opts in (UDP profile,
  SUBNET) the same participant sees it (the check can fail).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
import time

import pytest
from rosgraph_msgs.msg import Clock

from vs_bringup.graph import DomainLease, executable
from vs_interfaces.contract import TOPIC_TYPES, TOPICS, qos
from vs_interfaces.runtime import dds_environment

pytestmark = [pytest.mark.graph, pytest.mark.slow]

PROBE = textwrap.dedent("""
    import json, sys, time
    from vs_interfaces.runtime import prepare_environment
    prepare_environment()
    import rclpy
    rclpy.init()
    node = rclpy.create_node("vs_probe")
    end = time.monotonic() + float(sys.argv[1])
    seen = set()
    while time.monotonic() < end:
        rclpy.spin_once(node, timeout_sec=0.2)
        seen |= {n for n, _t in node.get_topic_names_and_types()}
    print("PROBE " + json.dumps(sorted(seen)))
    node.destroy_node()
    rclpy.shutdown()
""")


def probe(env: dict, seconds: float = 8.0, prefix: list[str] | None = None) -> set[str]:
    """Topics a fresh participant with ``env`` sees within ``seconds`` (the suite's contract topics only)."""
    r = subprocess.run(
        [*(prefix or []), sys.executable, "-c", PROBE, str(seconds)],
        env=env,
        capture_output=True,
        text=True,
        timeout=seconds + 120,
    )
    line = next((x for x in r.stdout.splitlines() if x.startswith("PROBE ")), None)
    assert line is not None, r.stdout[-2000:] + r.stderr[-2000:]
    return set(json.loads(line[6:])) & set(TOPIC_TYPES)


def test_another_domain_sees_none_of_the_graph(ros_graph):
    g = ros_graph
    clock = [0]
    g.node.create_subscription(Clock, TOPICS.clock, lambda m: clock.__setitem__(0, m.clock.sec + 1), qos("clock"))
    g.start_node("vs-sim", params={"clock_mode": "realtime"}, name="sim")
    g.spin_until(lambda: clock[0] > 0, 120, what="vs-sim's clock")
    env = dict(g.env)  # the graph's own environment: its domain, localhost discovery
    same = probe(env)
    lease = DomainLease()  # another domain no graph on this machine uses (not the neighbour id: it may be leased)
    try:
        other_id = lease.domain_id
        other = probe({**env, "ROS_DOMAIN_ID": str(other_id)})
    finally:
        lease.release()
    print(f"domain {env['ROS_DOMAIN_ID']}: the same domain sees {sorted(same)}; domain {other_id} sees {sorted(other)}")
    assert TOPICS.clock in same and TOPICS.joint_states in same, "the positive control saw nothing"
    assert not other, f"a participant on domain {other_id} sees the graph's topics {sorted(other)}"


def _netns(*cmd: str) -> None:
    subprocess.run(["ip", *cmd], check=True, capture_output=True, text=True)


@pytest.mark.skipif(os.geteuid() != 0, reason="network namespaces need root")
def test_a_node_started_by_hand_is_not_seen_from_another_network_namespace(tmp_path):
    tag = f"vsr{os.getpid() % 10000}"
    a, b = f"{tag}a", f"{tag}b"
    lease = DomainLease()  # a domain no other graph on this machine uses (shared memory crosses namespaces)
    domain = str(lease.domain_id)
    _netns("netns", "add", a)
    _netns("netns", "add", b)
    procs = []
    try:
        _netns("link", "add", f"{tag}x", "type", "veth", "peer", "name", f"{tag}y")
        _netns("link", "set", f"{tag}x", "netns", a)
        _netns("link", "set", f"{tag}y", "netns", b)
        for ns, dev, ip in ((a, f"{tag}x", "10.78.0.1/24"), (b, f"{tag}y", "10.78.0.2/24")):
            _netns("-n", ns, "addr", "add", ip, "dev", dev)
            _netns("-n", ns, "link", "set", "lo", "up")
            _netns("-n", ns, "link", "set", dev, "up")
            _netns("-n", ns, "route", "add", "224.0.0.0/4", "dev", dev)
        # a user's shell: no ROS_* discovery settings at all
        base = {k: v for k, v in os.environ.items() if not k.startswith(("ROS_", "FASTRTPS", "VS_FASTDDS"))}
        base.update(ROS_DOMAIN_ID=domain, HOME=os.environ.get("HOME", "/root"), ROS_LOG_DIR=str(tmp_path / "ros"))
        stranger = {
            **base,
            "ROS_AUTOMATIC_DISCOVERY_RANGE": "SUBNET",
            "ROS_STATIC_PEERS": "10.78.0.1",
            "VS_FASTDDS_PROFILE": "udp",
        }
        sim = executable("vs-sim")
        results = {}
        # the opt-in, as documented: the UDP profile (no loopback-only interface) and SUBNET discovery
        opt_in = {"ROS_AUTOMATIC_DISCOVERY_RANGE": "SUBNET", "VS_FASTDDS_PROFILE": "udp"}
        for label, extra in (
            ("default", {}),
            ("localhost_range_udp", {"VS_FASTDDS_PROFILE": "udp"}),
            ("opted_in", opt_in),
        ):
            log = open(tmp_path / f"sim_{label}.log", "wb")
            p = subprocess.Popen(
                ["ip", "netns", "exec", a, sim, "--ros-args", "-p", "clock_mode:=realtime"],
                env={**base, **extra},
                stdout=log,
                stderr=subprocess.STDOUT,
                start_new_session=True,
            )
            procs.append(p)
            time.sleep(3.0)
            assert p.poll() is None, (tmp_path / f"sim_{label}.log").read_text()[-2000:]
            results[label] = probe(stranger, 10.0, ["ip", "netns", "exec", b])
            p.send_signal(2)
            p.wait(timeout=30)
        print("seen from the other namespace: " + "; ".join(f"{k} {sorted(v)}" for k, v in results.items()))
        # ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST without the loopback-only profile stops announcing only: a
        # stranger that names this host as its static peer is answered (documented in docs/RELIABILITY.md)
        assert TOPICS.clock in results["localhost_range_udp"], results
        assert TOPICS.clock in results["opted_in"], "the positive control (SUBNET opt-in) saw nothing"
        assert not results["default"], f"a node started by hand is reachable: {sorted(results['default'])}"
    finally:
        for p in procs:
            if p.poll() is None:
                p.kill()
        subprocess.run(["ip", "netns", "del", a], capture_output=True)
        subprocess.run(["ip", "netns", "del", b], capture_output=True)
        lease.release()


def test_dds_environment_defaults_to_localhost_and_keeps_an_opt_in():
    assert dds_environment({})["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "LOCALHOST"
    assert dds_environment({"ROS_AUTOMATIC_DISCOVERY_RANGE": "SUBNET"})["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "SUBNET"
    assert "ROS_AUTOMATIC_DISCOVERY_RANGE" not in dds_environment({"ROS_LOCALHOST_ONLY": "0"})
