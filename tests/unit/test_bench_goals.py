"""benchmarks/bench_goals.py and bench_graph.node_figures: the goals table from a results document, and the
per-process figures from the harness's samples and a recording's frames (no graph run)."""

import json
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "benchmarks"))

import bench_goals  # noqa: E402
import bench_graph  # noqa: E402

S = 1_000_000_000


def _lockstep(rtf, cpu, core, cb, med, p99):
    per = {
        "vs-sim": {"callbacks": 1.2, "received": 1.0, "published": 11.0, "cpu_ms": cpu * 0.5, "core_ms": core * 0.6},
        "vs-recognition": {
            "callbacks": cb - 1.2,
            "received": cb - 1.2,
            "published": 3.0,
            "cpu_ms": cpu * 0.5,
            "core_ms": core * 0.4,
        },  # fmt: skip
    }
    return {
        "rtf": rtf,
        "rtf_vs_run": rtf,
        "image_to_command_ms": {"median": med, "p99": p99},
        "nodes": {
            "per_process": per,
            "total": {
                "cpu_ms": cpu,
                "core_ms": core,
                "outside_core_ms": cpu - core,
                "callbacks": cb,
                "received": cb,
                "published": 14.0,
            },  # fmt: skip
        },
        "losses": {},
    }


def _realtime(lost):
    keys = ("frames_due", "sim_late_frames", "sim_slipped_frames", "recognition_dropped_frames", "commands_missing")
    return {"losses": {**{k: 0 for k in keys}, "frames_due": 1800, "dropped_anywhere_fraction": lost}}


def _budget(render, ga):
    return {
        "stages": [{"stage": "render", "cpu_ms_under_load": render}, {"stage": "GA", "cpu_ms_under_load": ga}],
        "total_cpu_ms_under_load": render + ga + 2.0,
    }


def _doc(base=True):
    cur = {
        "budget": _budget(2.8, 2.4),
        "lockstep": [_lockstep(2.2, 20.0, 15.0, 28.0, 7.0, 13.0), _lockstep(2.4, 18.0, 13.0, 27.0, 6.0, 12.0)],
        "lockstep_640x480": _lockstep(1.3, 30.0, 22.0, 28.0, 9.0, 15.0),
        "realtime": [_realtime(0.0), _realtime(0.0005), _realtime(0.002)],
        "demo": {"wall_s": 12.0},
    }
    figures = {"current": cur}
    if base:
        figures["baseline"] = {
            "budget": _budget(6.6, 4.3),
            "lockstep": [_lockstep(1.1, 50.0, 20.0, 64.0, 12.5, 21.3)],
            "realtime": [_realtime(0.0)],
            "demo": {"wall_s": 19.3},
        }
        figures["baseline_commit"] = "0807c2f"
    return {"figures": figures, "provenance": {"git_commit": "abc", "date": "d", "cpu_model": "cpu"}}


def test_rows_take_the_median_of_the_lockstep_runs_and_the_worst_realtime_run():
    rows = {r["key"]: r for r in bench_goals.rows(_doc())}
    assert rows["rtf"]["measured"] == pytest.approx(2.3) and rows["rtf"]["met"]
    assert rows["cpu_ms"]["measured"] == pytest.approx(19.0) and rows["outside_ms"]["measured"] == pytest.approx(5.0)
    assert rows["callbacks"]["measured"] == pytest.approx(27.5)
    assert rows["latency"]["measured"] == [pytest.approx(6.5), pytest.approx(12.5)] and rows["latency"]["met"]
    assert rows["realtime_lost"]["measured"] == 0.002 and not rows["realtime_lost"]["met"]  # the worst of three
    assert rows["render_ms"]["met"] and rows["ga_ms"]["met"] and rows["demo_s"]["met"] and rows["rtf_640"]["met"]
    assert rows["rtf"]["baseline"] == pytest.approx(1.1) and rows["demo_s"]["baseline"] == 19.3
    assert rows["rtf_640"]["baseline"] is None  # not measured for the baseline
    unmet = bench_goals.rows(_doc())
    assert [r["key"] for r in unmet if not r["met"]] == ["realtime_lost"]


def test_docs_blocks_have_every_goal_the_node_table_and_the_baseline_column():
    text = bench_goals.docs_block(_doc())
    for _key, figure, goal, _test in bench_goals.GOALS:
        assert figure in text and goal in text
    assert "baseline 0807c2f" in text and "0.20 % ✗" in text and "2.30 ✓" in text
    nodes = bench_goals.nodes_block(_doc())
    assert "| vs-sim | " in nodes and "→" in nodes  # baseline → now in the per-process table
    alone = bench_goals.docs_block(_doc(base=False))
    assert "baseline" not in alone.split("\n")[0]
    assert "| vs-sim | 1.2 | " in bench_goals.nodes_block(_doc(base=False))  # no "baseline → now" per process


def _mcap_with_frames(path: Path, frame_ns: list[int], log_ns: list[int]) -> None:
    from vs_interfaces import cdr
    from vs_interfaces.mcap_core import McapSink

    sink = McapSink(path)
    sink.add_channel("/stereo/joint_states", "sensor_msgs/msg/JointState")
    for stamp, t in zip(frame_ns, log_ns):
        sink.write("/stereo/joint_states", cdr.joint_state(stamp // S, stamp % S, ["a"], [0.0]), t, t)
    sink.write("/stereo/joint_states", cdr.joint_state(0, 0, ["a"], [0.0]), log_ns[-1], log_ns[-1])  # frame 0 again
    sink.close()


def test_node_figures_count_per_frame_over_the_window(tmp_path):
    """Frames every 10 ms of wall time from t = 100 s; a process whose counters grow by 3 callbacks, 2 messages and
    1 ms of CPU per frame reads exactly that, over the frames between its samples inside the window."""
    t0 = 100 * S
    frames = [t0 + k * 10_000_000 for k in range(1000)]  # 10 s of frames
    _mcap_with_frames(tmp_path / "run.mcap", [k * 33_333_333 for k in range(1000)], frames)
    rows = []
    for i in range(25):  # a sample every 0.5 s from t0
        t = t0 + i * S // 2
        n = sum(1 for f in frames if f <= t)
        rows.append({"t_ns": t, "pid": 1, "argv0": "vs-sim", "callbacks": 3 * n, "received": 2 * n, "timers": n,
                     "services": 0, "published": 2 * n, "cpu_s": n * 1e-3})  # fmt: skip
    (tmp_path / "c.jsonl").write_text("\n".join(json.dumps(r) for r in rows) + "\n")
    fig = bench_graph.node_figures(tmp_path / "c.jsonl", tmp_path / "run.mcap")
    sim = fig["per_process"]["vs-sim"]
    assert sim["callbacks"] == pytest.approx(3.0) and sim["received"] == pytest.approx(2.0)
    assert sim["published"] == pytest.approx(2.0) and sim["cpu_ms"] == pytest.approx(1.0)
    # the window: from 2 s after frame 0 to 0.5 s before the last frame, at the samples that bracket it
    assert 650 <= sim["frames"] <= 800
    assert fig["total"]["callbacks"] == pytest.approx(3.0)
    assert "outside_core_ms" not in fig["total"]  # no node reported its core: nothing to subtract
