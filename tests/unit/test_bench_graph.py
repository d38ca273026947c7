"""benchmarks/bench_graph.py: what a realtime run lost, from the nodes' /diagnostics and the recording."""

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "benchmarks"))

import bench_graph  # noqa: E402


def test_losses_count_each_kind_against_the_frames_due():
    diag = {
        "vs_sim": {"frames": 590, "late_frames": 6, "slipped_frames": 10, "stale_stops": 1},
        "vs_recognition": {"dropped_frames": 4, "pairs_processed": 585},
    }
    lo = bench_graph.losses(diag, {"frames": 590, "image_to_command_missing_frames": 5})
    assert lo["frames_due"] == 600  # published + never rendered
    assert (lo["sim_late_frames"], lo["sim_slipped_frames"], lo["recognition_dropped_frames"]) == (6, 10, 4)
    assert lo["commands_missing"] == 5 and lo["stale_stops"] == 1
    assert lo["fractions"]["sim_slipped_frames"] == pytest.approx(10 / 600)
    assert lo["dropped_anywhere_fraction"] == pytest.approx((10 + 6 + 5) / 600)
    nothing = bench_graph.losses({}, {"frames": 0})
    assert nothing["dropped_anywhere_fraction"] is None and nothing["diagnostics_found"] == []


def test_parse_config():
    assert bench_graph.parse_config("lockstep:off") == {"mode": "lockstep", "images": "off"}
    assert bench_graph.parse_config("realtime:off:640x480:400") == {
        "mode": "realtime",
        "images": "off",
        "size": (640, 480),
        "population": 400,
    }
    with pytest.raises(SystemExit, match="want mode:images"):
        bench_graph.parse_config("realtime")


def test_cpu_cores_per_node_between_first_and_last_sample():
    # (wall s, CPU s) of each node's first and last sample
    first = {"vs-sim": (1.0, 1.0), "vs-servo": (1.0, 0.5), "vs-record": (5.0, 2.0)}
    last = {"vs-sim": (11.0, 9.0), "vs-servo": (11.0, 1.5), "vs-record": (6.0, 3.0)}
    c = bench_graph.cpu_cores(first, last)
    assert c["per_node"] == {"vs-sim": 0.8, "vs-servo": 0.1}  # vs-record: seen for < 2 s, left out
    assert c["total"] == pytest.approx(0.9)
    assert bench_graph.cpu_cores({}, {}) == {"per_node": {}, "total": None}
    assert bench_graph.parse_config("realtime:off::24") == {"mode": "realtime", "images": "off", "population": 24}
