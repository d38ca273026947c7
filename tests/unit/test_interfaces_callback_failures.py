"""vs_interfaces.ros_main.CallbackFailures: every escaped exception counted by type, the first of each type logged
with its traceback, later ones throttled (a Python logger stands in for the node's: same error() call)."""

import logging
import threading

from vs_interfaces.ros_main import CallbackFailures


def raise_and_report(failures, exc):
    try:
        raise exc
    except Exception as e:  # noqa: BLE001
        failures.failed(e, "the test callback")


def test_counted_by_type_first_with_traceback_then_throttled(caplog):
    log = logging.getLogger("vs_test_failures")
    f = CallbackFailures(log, period=3600.0)
    with caplog.at_level(logging.ERROR, logger="vs_test_failures"):
        for _ in range(5):
            raise_and_report(f, RuntimeError("boom"))
        raise_and_report(f, KeyError("k"))
    assert f.snapshot() == {"RuntimeError": 5, "KeyError": 1}
    lines = [r.getMessage() for r in caplog.records]
    assert len(lines) == 2  # one per type: the other four RuntimeErrors fall within the throttle period
    assert lines[0].startswith("[callback:RuntimeError] the test callback raised RuntimeError('boom')")
    assert "Traceback (most recent call last)" in lines[0] and "raise exc" in lines[0]
    assert lines[1].startswith("[callback:KeyError]")


def test_throttled_line_carries_the_count(caplog):
    log = logging.getLogger("vs_test_failures2")
    f = CallbackFailures(log, period=0.0)  # no throttling: every failure gets a line
    with caplog.at_level(logging.ERROR, logger="vs_test_failures2"):
        for _ in range(3):
            raise_and_report(f, ValueError("v"))
    lines = [r.getMessage() for r in caplog.records]
    assert len(lines) == 3 and "Traceback" not in lines[1] and lines[2].endswith("(3 ValueError so far)")


def test_thread_safe_counts():
    f = CallbackFailures(logging.getLogger("vs_test_failures3"), period=3600.0)
    threads = [
        threading.Thread(target=lambda: [raise_and_report(f, OSError("x")) for _ in range(200)]) for _ in range(4)
    ]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert f.snapshot() == {"OSError": 800}
