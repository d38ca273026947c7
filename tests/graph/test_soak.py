"""The 10-minute soak (issue #31, item 4; `make test-long`): benchmarks/bench_soak.py's realtime E2 run, sampled
every minute. What it must show whatever the machine's speed: a sample every minute, every node's memory flat
within 5 % after the first minute, no diagnostics counter that goes down or below zero, the recording read to its
end, the sim's clock following the wall clock. The frames lost depend on the machine's load: they are the
benchmark's figure (benchmarks/results/soak.json), printed here, not asserted."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "benchmarks"))

import bench_soak  # noqa: E402

pytestmark = [pytest.mark.graph, pytest.mark.slow, pytest.mark.long]


def test_ten_minutes_of_realtime_e2_hold_memory_counters_and_clock(tmp_path):
    fig = bench_soak.measure(10.0, 60.0, [], tmp_path)
    s = fig["summary"]
    print("soak:", {k: s[k] for k in ("rss_max_dev", "lost", "drift_s_end", "mcap_mb_per_min")})
    assert s["samples"] >= 10
    assert set(s["rss"]) >= {"vs-sim", "vs-recognition", "vs-servo", "vs-record"}, s["rss"]
    assert s["goals"]["rss_flat"], s["rss"]
    assert s["goals"]["no_counter_reset_or_overflow"], (s["counter_resets"], s["counter_negative"])
    last = fig["rows"][-1]
    assert last["sim_s"] >= 480.0, last["sim_s"]  # the recording holds the run to its end
    # every 1/30 s of sim time is a frame, published or (counted) slipped
    assert abs(last["lost"]["frames_due"] - 30 * last["sim_s"]) <= 60, last["lost"]
    # realtime: sim time follows wall time; what vs-sim cannot keep up with it slips (counted), it does not lag
    assert abs(s["drift_s_end"]) < 1.0, s["drift_s_end"]
