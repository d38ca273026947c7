"""benchmarks/bench_loop_bias.py: the sub-pixel shifts of a pose (no render)."""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "benchmarks"))

import bench_loop_bias as bl  # noqa: E402


def test_a_shift_moves_one_axis_of_the_pose_by_millimetres_and_keeps_the_scenario():
    names = bl.shifted_poses(["1.3 m"], "y", [0.0, 0.35])
    assert names == ["1.3 m y+0.00 mm", "1.3 m y+0.35 mm"]
    scenario, base = bl.POSES["1.3 m"]
    moved_scenario, moved = bl.POSES[names[1]]
    assert moved_scenario == scenario
    assert abs(moved[1] - base[1] - 0.35e-3) < 1e-12
    assert [m for i, m in enumerate(moved) if i != 1] == [b for i, b in enumerate(base) if i != 1]


def _sweep(root, name, runs):
    (root / name).mkdir(parents=True)
    (root / name / "sweep.json").write_text(__import__("json").dumps({"expected_commit": "abc", "runs": runs}))


def _run(seed, rms, after, acquired=0.5):
    near = {"fraction_after_acquisition": after, "acquired_s": None if after is None else acquired}
    return {"seed": seed, "hand_error": {"rms_whole": dict(zip("xyz", rms))}, "recognition": {"near": near},
            "fitness_mean": 0.9, "fitness_mean_steady": 0.91, "estimates": {"invalid_fraction": 0.01}}  # fmt: skip


def test_still_camera_counts_the_runs_within_both_goals(tmp_path):
    """A run counts when each RMS is <= 5 mm and >= 98 % of the frames after acquisition are near the truth; a run
    that never acquired counts as missing in the near figure and never as within the goals."""
    _sweep(tmp_path, "paper_still_1.3m", [_run(1, (1.0, 4.0, 1.0), 0.99), _run(2, (1.0, 5.5, 1.0), 0.99),
                                          _run(3, (0.0, 0.0, 0.0), None), _run(4, (1.0, 1.0, 1.0), 0.97)])  # fmt: skip
    doc = bl.still_camera([("narrow", tmp_path)])
    (row,) = doc["rows"]  # no 0.9 m sweep under this directory: no row for it
    assert (row["label"], row["pose"], row["commit"], row["seeds"]) == ("narrow", "1.3 m", "abc", [1, 2, 3, 4])
    assert row["runs_within_goals"] == 1
    assert row["near_after_acquisition"]["missing"] == 1 and row["near_after_acquisition"]["n"] == 3
    assert row["rms_y_mm"]["mean"] == 2.625
