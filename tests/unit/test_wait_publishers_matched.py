"""vs_interfaces.ros_main.wait_publishers_matched with stand-in node and publishers (the logic, not DDS; the real
respawn over DDS: tests/graph/test_reliability_faults.py). Time is the test's own clock, advanced by each poll's
sleep, so how many polls fit in a timeout does not depend on the machine's load."""

from functools import partial

from vs_interfaces.ros_main import wait_publishers_matched


class Clock:
    """Wall seconds that pass only when the function sleeps."""

    def __init__(self):
        self.t = 0.0

    def __call__(self):
        return self.t

    def sleep(self, dt):
        self.t += dt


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


def _wait(clock, *args, **kw):
    return wait_publishers_matched(*args, **kw, clock=clock, sleep=clock.sleep)


def test_returns_once_matched_without_waiting_for_the_timeout():
    # unmatched on the first polls, then matched, the graph unchanged: no settle -> at once, not at the timeout
    clock = Clock()
    assert _wait(clock, Graph([2]), [Pub("/a", [0, 1, 2])], timeout=30.0, poll=0.01) == {}
    assert abs(clock.t - 0.02) < 1e-9  # two polls unmatched, the third matched


def test_settle_restarts_when_a_new_subscriber_appears_and_times_out_unmatched():
    # matched at once, but a third reader appears in the graph and is never matched: unmatched at the timeout
    clock = Clock()
    short = _wait(clock, Graph([2, 2, 3]), [Pub("/a", [2])], timeout=0.2, poll=0.01, settle=0.5)
    assert short == {"/a": (2, 3)} and clock.t >= 0.2
    # a stable, matched graph returns after the settle time, not at the timeout
    clock = Clock()
    assert _wait(clock, Graph([2]), [Pub("/a", [2])], timeout=30.0, poll=0.01, settle=0.1) == {}
    assert 0.1 <= clock.t < 0.2


def test_a_named_subscriber_node_must_be_seen_on_every_topic():
    # matched and stable, but the recorder is not seen subscribing (not in the graph, then only on /b of /a, /b):
    # missing at the timeout, named with the topic it is not seen on
    clock = Clock()
    pubs = [Pub("/a", [1]), Pub("/b", [1])]
    graph = Graph([1], [{}, {"vs_record": ["/b", "/other"]}])
    short = _wait(clock, graph, pubs, timeout=0.2, poll=0.01, subscriber_nodes=["vs_record"])
    assert short == {"node vs_record": ["/a"]} and clock.t >= 0.2
    # never seen at all: both topics named
    only = partial(_wait, Clock(), Graph([1], [{}]), [Pub("/a", [1]), Pub("/b", [1])], 0.2, 0.01)
    assert only(subscriber_nodes=["vs_record"]) == {"node vs_record": ["/a", "/b"]}
    # it appears on both after a few polls (and the publishers matched it: 2 of 2): done, before the timeout
    clock = Clock()
    graph = Graph([1, 1, 1, 2], [{}, {}, {}, {"vs_record": ["/a", "/b"]}])
    pubs = [Pub("/a", [1, 1, 1, 2]), Pub("/b", [1, 1, 1, 2])]
    assert _wait(clock, graph, pubs, 30.0, 0.01, subscriber_nodes=["vs_record"]) == {}
    assert clock.t < 0.1
