"""benchmarks/bench_goals.py: the measured reasons of the goals table (from a results document, no run)."""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "benchmarks"))

import bench_goals  # noqa: E402


def _doc(with_cores: bool) -> dict:
    stages = [
        {"node": "vs-sim", "stage": "physics", "cpu_ms_under_load": 2.0},
        {"node": "vs-sim", "stage": "render", "cpu_ms_under_load": 7.0},
        {"node": "vs-recognition", "stage": "GA", "cpu_ms_under_load": 4.0},
    ]
    run = {"rtf": 0.5, "losses": {}}
    if with_cores:
        run["cpu_cores"] = {"per_node": {"vs-sim": 0.6, "vs-recognition": 0.3}, "total": 0.9}
    return {"figures": {"budget": {"320x240_pop100": {"stages": stages}}, "runs": {"lockstep": run}}}


def test_node_table_turns_cores_into_cpu_ms_per_frame_beside_the_budget():
    lines = bench_goals.node_table(_doc(True))
    rows = {line.split(" | ")[0].lstrip("| "): line for line in lines if line.startswith("| vs-") or "| all" in line}
    # 0.6 cores at RTF 0.5: 0.6 x 33.3 ms / 0.5 per frame; the budget's vs-sim stages sum to 9.0
    assert rows["vs-sim"] == f"| vs-sim | 9.0 | {0.6 * 1000 / 30 / 0.5:.1f} |"
    assert rows["vs-recognition"] == f"| vs-recognition | 4.0 | {0.3 * 1000 / 30 / 0.5:.1f} |"
    assert rows["all"] == f"| all | 13.0 | {0.9 * 1000 / 30 / 0.5:.1f} |"


def test_an_older_results_file_without_cpu_gets_no_table_and_no_reason_part():
    assert bench_goals.node_table(_doc(False)) == []
    assert bench_goals._cores({"rtf": 1.0}) == "" and bench_goals._isolated(None) == ""
    assert bench_goals._ga_cost(None) == ""


def test_ga_cost_reason_names_the_first_pattern_and_the_ratios():
    cost = {
        "rows": [
            {
                "population": 100,
                "variants": [
                    {
                        "variant": "default (rim 128+128, balls and rods)",
                        "ms": 4.0,
                        "default_over_this": {"median": 1.0},
                    },
                    {"variant": "balls only (rim 128+128)", "ms": 2.0, "default_over_this": {"median": 2.0}},
                    {"variant": "first pattern (32+32, none)", "ms": 1.0, "default_over_this": {"median": 4.0}},
                ],
            }
        ]
    }
    text = bench_goals._ga_cost(cost)
    assert "population 100: 1.00 ms with the first pattern" in text
    assert "the default costs 4.00× that (2.00× the balls-only model)" in text


def test_cores_reason_puts_the_graph_s_cpu_per_frame_against_what_the_goal_leaves():
    run = {"rtf": 0.5, "cpu_cores": {"per_node": {"vs-sim": 0.6, "vs-recognition": 0.3}, "total": 0.9}}
    text = bench_goals._cores(run, {"total_cpu_ms_under_load": 13.0}, 22.2)
    per_frame = 0.9 * 1000 / 30 / 0.5
    assert "its nodes used 0.90 of the 2 cores (sim 0.60, recognition 0.30)" in text
    assert f": {per_frame:.1f} ms CPU per frame, {per_frame - 13.0:.1f} ms of it outside" in text
    assert "against 2 × 22.2 ms of the 2 cores per frame" in text
