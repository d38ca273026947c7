"""benchmarks/bench_recorder.py: the recorder's figures and the docs table from a results document (no graph run)."""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "benchmarks"))

import bench_recorder  # noqa: E402


def _run(rec_cpu, mb_sim, mb_wall, lost):
    return {
        "rtf": 1.5,
        "rtf_vs_run": 2.0,
        "mcap_mb": 10.0,
        "mcap_mb_per_sim_min": mb_sim,
        "mcap_mb_per_wall_min": mb_wall,
        "losses": {"dropped_anywhere_fraction": lost},
        "rss_mb": {"vs-record": {"end": 80.0}},
        "nodes": {
            "per_process": {"vs-record": {"cpu_ms": rec_cpu, "core_ms": rec_cpu / 2, "callbacks": 12.0}},
            "total": {"cpu_ms": 30.0},
        },
    }


def _doc():
    runs = {
        "lockstep": {
            "all": [_run(2.0, 300.0, 600.0, 0.0), _run(4.0, 310.0, 610.0, 0.0)],
            "off": [_run(1.0, 5.0, 9.0, 0.0)],
        },  # noqa: E501
        "realtime": {"all": [_run(3.0, 300.0, 301.0, 0.002)], "off": [_run(1.5, 5.0, 5.0, 0.0)]},
    }
    return {
        "provenance": {"commit": "abc", "date": "2026-12-25"},
        "figures": {"lockstep_s": 30.0, "realtime_s": 60.0, "runs": runs},
    }  # noqa: E501


def test_the_figures_are_the_medians_of_each_setting():
    s = bench_recorder.summary(_doc())
    assert s[("lockstep", "all")]["recorder_cpu_ms"] == 3.0
    assert s[("lockstep", "off")]["mb_per_sim_min"] == 5.0
    assert s[("realtime", "all")]["rtf"] == 2.0  # vs-run's own figure wins over the recording's


def test_the_table_reads_sim_minutes_in_lockstep_and_wall_minutes_in_realtime():
    text = bench_recorder.docs_block(_doc())
    rows = [line for line in text.splitlines() if line.startswith("| lockstep") or line.startswith("| realtime")]
    assert len(rows) == 4
    assert "| 305.0 (sim) |" in rows[0] and "| 301.0 (wall) |" in rows[2]
    assert "0.20 %" in rows[2] and "median of 2 interleaved runs" in text
