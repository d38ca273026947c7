"""benchmarks/bench_soak.py: the per-minute rows and the goals from synthetic samples (no graph run)."""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "benchmarks"))

import bench_soak  # noqa: E402

S = 1_000_000_000
T0 = 1_700_000_000 * S


def _samples(rss_of_minute, minutes=5):
    return [
        {
            "t_s": 60.0 * k,
            "wall_ns": T0 + 60 * k * S,
            "rss_mb": dict.fromkeys(NODES, rss_of_minute(k)),
            "mcap_mb": 100.0 * k,
        }  # noqa: E501
        for k in range(minutes + 1)
    ]


def _diag(frames_at, extra=lambda k: {}):
    return {
        "vs_sim": [(T0 + 60 * k * S - S // 2, {"frames": frames_at(k), "late_frames": 0, **extra(k)}) for k in range(6)]
    }


def _clock(lag_s_at_minute):
    return [(T0 + 60 * k * S, int((60 * k - lag_s_at_minute(k)) * S)) for k in range(6)]


NODES = bench_soak.bench_graph.NODES
FINAL_OK = {"frames_due": 9000, "dropped_anywhere_fraction": 0.0}


def test_rows_carry_the_counters_and_the_drift_at_each_sample():
    rows = bench_soak.rows_of(_samples(lambda k: 100.0), _diag(lambda k: 1800 * k), _clock(lambda k: 0.01 * k))
    assert [r["counters"]["vs_sim"]["frames"] for r in rows] == [0, 1800, 3600, 5400, 7200, 9000]
    assert rows[0]["drift_s"] == 0.0
    assert abs(rows[5]["drift_s"] + 0.05) < 1e-9  # sim 50 ms behind wall after 5 min


def test_flat_memory_and_no_reset_meet_the_goals():
    rows = bench_soak.rows_of(_samples(lambda k: 100.0 + 0.5 * k), _diag(lambda k: 1800 * k), _clock(lambda k: 0))
    s = bench_soak.judge(rows, 60.0, FINAL_OK)
    assert s["goals"] == {"rss_flat": True, "frames_lost": True, "no_counter_reset_or_overflow": True}
    assert s["rss"]["vs-sim"]["at_1min"] == 100.5 and abs(s["mcap_mb_per_min"] - 100.0) < 1e-9


def test_memory_growing_after_the_first_minute_fails_the_goal():
    rows = bench_soak.rows_of(
        _samples(lambda k: 20.0 if k == 0 else 100.0 * (1 + 0.02 * k)), _diag(lambda k: 1800 * k), _clock(lambda k: 0)
    )  # noqa: E501
    s = bench_soak.judge(rows, 60.0, FINAL_OK)
    assert not s["goals"]["rss_flat"] and s["rss_max_dev"] > 0.05  # the start-up growth (minute 0) is not judged


def test_a_counter_that_goes_down_is_a_reset_and_lost_frames_fail():
    rows = bench_soak.rows_of(
        _samples(lambda k: 100.0), _diag(lambda k: 1800 * k if k < 4 else 10), _clock(lambda k: 0)
    )
    s = bench_soak.judge(rows, 60.0, {"frames_due": 9000, "dropped_anywhere_fraction": 0.002})
    assert s["counter_resets"] == ["vs_sim.frames: 5400 -> 10 at 240 s"]
    assert s["goals"] == {"rss_flat": True, "frames_lost": False, "no_counter_reset_or_overflow": False}
    final = {"frames_due": 9000, "dropped_anywhere_fraction": 0.002}
    fig = {"minutes": 5, "period_s": 60, "rows": rows, "final_losses": final}
    text = bench_soak.docs_block({"provenance": {"commit": "abc"}, "figures": fig})
    assert "0.200 % ✗" in text and "| vs-sim | 100.0 | 100.0 | 0.0 % |" in text


def test_a_sample_after_the_nodes_stopped_is_not_judged_but_reported():
    samples = _samples(lambda k: 100.0)
    samples.append({"t_s": 360.0, "wall_ns": T0 + 360 * S, "rss_mb": {"vs-run": 1800.0}, "mcap_mb": 500.0})
    rows = bench_soak.rows_of(samples, _diag(lambda k: 1800 * k), _clock(lambda k: 0))
    s = bench_soak.judge(rows, 60.0, FINAL_OK)
    assert s["samples"] == 6 and s["rss_max_dev"] == 0.0 and s["analysis_rss_mb"] == 1800.0


def test_late_frames_are_split_by_the_hypervisors_steal_time():
    rows = []
    for i, (steal, late) in enumerate(((0.0, 0), (0.3, 0), (9.0, 40), (9.5, 41), (20.0, 90))):
        rows.append({"t_s": 60.0 * i, "cpu_steal_s": steal, "lost": {"late": late, "slipped": 2 * (late > 50)}})
    got = bench_soak.steal_split(rows)
    assert got["quiet"] == {"intervals": 2, "late_or_slipped": 1, "steal_s": 0.8}
    assert got["stolen"] == {"intervals": 2, "late_or_slipped": 91, "steal_s": 19.2}
