"""benchmarks/bench_recorder_backlog.py: the windows before the stop and at the end, from synthetic samples."""

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "benchmarks"))

import bench_recorder_backlog as bb  # noqa: E402


def _samples(level_at):
    return [(float(t), dict.fromkeys(bb.PARTS, level_at(t))) for t in range(0, 101)]


def test_the_step_is_the_end_window_less_the_window_before_the_stop():
    out = bb.step(_samples(lambda t: 100.0 if t < 45 else 106.0), t_stop=40.0, before=15.0, after=40.0)
    assert out["before_mib"]["VmRSS"] == 100.0
    assert out["after_mib"]["RssShmem"] == 106.0
    assert out["step_mib"] == dict.fromkeys(bb.PARTS, 6.0)


def test_the_backlog_burst_right_after_the_stop_is_not_averaged_in():
    spike = _samples(lambda t: 200.0 if 41 <= t <= 50 else 100.0)
    assert bb.step(spike, t_stop=40.0, before=15.0, after=40.0)["step_mib"]["VmRSS"] == 0.0


def test_a_window_without_samples_is_an_error():
    with pytest.raises(ValueError, match="no sample"):
        bb.step(_samples(lambda t: 1.0)[50:], t_stop=40.0, before=15.0, after=40.0)


def test_a_change_that_rounds_to_zero_has_no_minus():
    assert bb._signed(-0.04) == "+0.0" and bb._signed(-0.7) == "-0.7" and bb._signed(3.44) == "+3.4"
