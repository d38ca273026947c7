"""vs_interfaces.health: counters -> OK / WARN / ERROR and key/values, as /diagnostics reports them."""

import pytest

from vs_interfaces.health import Counters, HealthMonitor, Level, evaluate, key_values


def test_ok_when_nothing_happened():
    level, message = evaluate(Counters(), None)
    assert level is Level.OK and message == "ok"
    assert dict(key_values(Counters())) == {
        "callback_failures": "0",
        "bad_inputs": "0",
        "dropped_frames": "0",
        "late_commands": "0",
    }


def test_key_values_carry_every_counter():
    c = Counters(
        {"clock": 3, "frame_id": 1}, {"RuntimeError": 2}, dropped_frames=5, late_commands=7, extra={"frames": 40}
    )
    kv = dict(key_values(c))
    assert kv == {
        "callback_failures": "2",
        "bad_inputs": "4",
        "dropped_frames": "5",
        "late_commands": "7",
        "callback_failure.RuntimeError": "2",
        "bad_input.clock": "3",
        "bad_input.frame_id": "1",
        "frames": "40",
    }


def test_levels_from_what_grew_within_the_window():
    m = HealthMonitor(window=10.0)
    assert m.report(0.0, Counters()).level is Level.OK
    r = m.report(1.0, Counters({"clock": 2}))
    assert r.level is Level.WARN and "2 bad input(s) recently (clock x2)" in r.message
    r = m.report(2.0, Counters({"clock": 2}, {"RuntimeError": 1}))
    assert r.level is Level.ERROR and "1 callback failure(s) recently, 1 in all (RuntimeError x1)" in r.message
    assert r.value("callback_failures") == "1"
    for t in range(3, 12):
        r = m.report(float(t), Counters({"clock": 2}, {"RuntimeError": 1}))
        assert r.level is Level.ERROR, t  # the failure at t = 2 is within the last 10 s
    r = m.report(12.0, Counters({"clock": 2}, {"RuntimeError": 1}))
    assert r.level is Level.WARN and r.message == "1 callback failure(s) earlier"  # no new one: WARN, count kept
    r = m.report(13.0, Counters({"clock": 3}, {"RuntimeError": 1}))
    assert r.level is Level.WARN and "1 bad input(s) recently (clock x1)" in r.message
    r = m.report(13.5, Counters({"clock": 3}, {"RuntimeError": 5}))
    assert r.level is Level.ERROR and "4 callback failure(s) recently, 5 in all" in r.message


def test_bad_inputs_age_out_to_ok():
    m = HealthMonitor(window=2.0)
    m.report(0.0, Counters())
    assert m.report(1.0, Counters({"joint_state": 1})).level is Level.WARN
    assert m.report(2.5, Counters({"joint_state": 1})).level is Level.WARN  # baseline t = 0.0: still recent
    r = m.report(3.0, Counters({"joint_state": 1}))
    assert r.level is Level.OK and r.value("bad_input.joint_state") == "1"  # baseline t = 1.0


def test_window_must_be_positive():
    with pytest.raises(ValueError, match="window"):
        HealthMonitor(window=0.0)
