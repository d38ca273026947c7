"""vs_interfaces.ros_main.wait_publishers_matched with stand-in node and publishers (the logic, not DDS; the real
respawn over DDS: tests/graph/test_reliability_faults.py)."""

import time

from vs_interfaces.ros_main import wait_publishers_matched


class Pub:
    def __init__(self, topic, matched):
        self.topic_name, self._matched = topic, list(matched)

    def get_subscription_count(self):
        return self._matched.pop(0) if len(self._matched) > 1 else self._matched[0]


class Graph:
    def __init__(self, shown, nodes=None):
        self._shown = list(shown)
        self._nodes = list(nodes or [{}])  # per poll: {node name: topics it subscribes to}; the last one stays

    def count_subscribers(self, topic):
        return self._shown.pop(0) if len(self._shown) > 1 else self._shown[0]

    def get_subscriber_names_and_types_by_node(self, name, namespace):
        seen = self._nodes.pop(0) if len(self._nodes) > 1 else self._nodes[0]
        if name not in seen:
            from rclpy.node import NodeNameNonExistentError

            raise NodeNameNonExistentError(f"node {name} not found")
        return [(t, ["some/msg/Type"]) for t in seen[name]]


def test_returns_once_matched_without_waiting_for_the_timeout():
    # unmatched on the first polls, then matched, the graph unchanged: no settle -> at once, not at the timeout
    t0 = time.monotonic()
    assert wait_publishers_matched(Graph([2]), [Pub("/a", [0, 1, 2])], timeout=30.0, poll=0.001) == {}
    assert time.monotonic() - t0 < 10.0


def test_settle_restarts_when_a_new_subscriber_appears_and_times_out_unmatched():
    # matched at once, but a third reader appears in the graph and is never matched: unmatched at the timeout
    t0 = time.monotonic()
    short = wait_publishers_matched(Graph([2, 2, 3]), [Pub("/a", [2])], timeout=0.2, poll=0.001, settle=0.5)
    assert short == {"/a": (2, 3)} and time.monotonic() - t0 >= 0.2
    # a stable, matched graph returns after the settle time
    t0 = time.monotonic()
    assert wait_publishers_matched(Graph([2]), [Pub("/a", [2])], timeout=30.0, poll=0.001, settle=0.1) == {}
    assert 0.1 <= time.monotonic() - t0 < 10.0


def test_a_named_subscriber_node_must_be_seen_on_every_topic():
    # matched and stable, but the recorder is not seen subscribing (not in the graph, then only on /b of /a, /b):
    # missing at the timeout, named with the topic it is not seen on
    pubs = [Pub("/a", [1]), Pub("/b", [1])]
    graph = Graph([1], [{}, {"vs_record": ["/b", "/other"]}])
    short = wait_publishers_matched(graph, pubs, timeout=0.2, poll=0.001, subscriber_nodes=["vs_record"])
    assert short == {"node vs_record": ["/a"]}
    # it appears on both after a few polls (and the publishers matched it: 2 of 2): done, before the timeout
    graph = Graph([1, 1, 1, 2], [{}, {}, {}, {"vs_record": ["/a", "/b"]}])
    pubs = [Pub("/a", [1, 1, 1, 2]), Pub("/b", [1, 1, 1, 2])]
    t0 = time.monotonic()
    assert wait_publishers_matched(graph, pubs, 30.0, 0.001, subscriber_nodes=["vs_record"]) == {}
    assert time.monotonic() - t0 < 10.0
