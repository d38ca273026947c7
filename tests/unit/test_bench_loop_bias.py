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
