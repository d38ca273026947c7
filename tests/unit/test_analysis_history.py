"""History (time × signals) and the one settling-time definition, shared by the kinematic loop and the analysis."""

from __future__ import annotations

import numpy as np
import pytest

from vs_analysis.history import History
from vs_analysis.metrics import overshoot, reversals, settling, settling_time


def test_history_columns_by_name_and_attribute():
    h = History.from_rows([0.0, 0.1, 0.2], {"q": [[1, 2], [3, 4], [5, 6]], "status": [0, 0, 1]})
    assert h.q.shape == (3, 2) and h["status"].tolist() == [0, 0, 1] and len(h) == 3
    late = h.select(h.t >= 0.1)
    assert late.t.tolist() == [0.1, 0.2] and late.q[0].tolist() == [3, 4]
    with pytest.raises(AttributeError, match="no signal 'nope'"):
        _ = h.nope
    with pytest.raises(ValueError, match="signal 'q' has 2 rows, t has 3"):
        History(np.zeros(3), {"q": np.zeros((2, 7))})


def test_settling_is_per_component_of_the_signal_from_the_first_row():
    t = 10.0 + np.arange(6)  # rows from t = 10 s: settling is counted from the first row
    err = np.zeros((6, 6))
    err[:3, 0] = 0.004  # within ±5 mm ...
    err[:3, 1] = -0.004  # ... per component, although the norm (5.7 mm) is not
    err[:2, 4] = 0.01  # orientation outside ±0.005 until row 2
    h = History(t, {"e0_dpsi": err})
    assert settling(h) == {"position_s": 0.0, "orientation_s": 2.0, "all_s": 2.0}
    assert settling(h, position_band=0.003)["position_s"] == 3.0
    assert settling_time(h.t - h.t[0], err[:, 4:5], [0.005]) == 2.0
    err[-1, 2] = 0.1  # out at the end: never settled
    assert settling(History(t, {"e0_dpsi": err}))["all_s"] is None


def test_overshoot_and_reversals():
    err = np.array([[0.1, 0.0], [0.02, 0.0], [-0.03, 0.0], [0.0, 0.0]])
    np.testing.assert_allclose(overshoot(err), [0.03, 0.0])
    cmd = np.array([[1.0], [-1.0], [1.0], [0.0]])
    assert reversals(np.arange(4.0), cmd) == 2 and reversals(np.arange(4.0), cmd, window_start=1.0) == 1


def test_a_topic_outside_the_per_frame_ones_is_decoded_only_when_asked_for(tmp_path):
    """load_recording keeps /clock (and /tf, the markers ...) serialized until a figure reads it: the same
    stream as decoding at once, and counting or listing topics decodes nothing."""
    from mcap_setup import write_synthetic

    from vs_analysis.history import LazyStreams, load_recording
    from vs_interfaces.contract import TOPICS

    rec = load_recording(write_synthetic(tmp_path / "run.mcap"))
    assert isinstance(rec.streams, LazyStreams)
    assert TOPICS.clock in rec.streams._raw and TOPICS.pose_estimate not in rec.streams._raw
    n = rec.streams.count(TOPICS.clock)
    assert n > 0 and rec.has(TOPICS.clock) and TOPICS.clock in rec.topics()
    assert TOPICS.clock in rec.streams._raw  # has(), topics() and count() decoded nothing
    clock = rec.stream(TOPICS.clock)
    assert len(clock) == n and TOPICS.clock not in rec.streams._raw and rec.stream(TOPICS.clock) is clock
    assert np.all(np.diff(clock.stamps) > 0) and clock.stamps[0] == int(clock.msgs[0].clock.sec) * 10**9 + int(
        clock.msgs[0].clock.nanosec
    )
    with pytest.raises(KeyError):
        rec.streams["/not/recorded"]
    assert not rec.has("/not/recorded")
