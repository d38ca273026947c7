"""vs_interfaces.ros_main.wait_publishers_matched with stand-in node and publishers (the logic, not DDS)."""

import time

from vs_interfaces.ros_main import wait_publishers_matched


class Pub:
    def __init__(self, topic, matched):
        self.topic_name, self._matched = topic, list(matched)

    def get_subscription_count(self):
        return self._matched.pop(0) if len(self._matched) > 1 else self._matched[0]


class Graph:
    def __init__(self, shown):
        self._shown = list(shown)

    def count_subscribers(self, topic):
        return self._shown.pop(0) if len(self._shown) > 1 else self._shown[0]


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
