"""benchmarks/bench_fresh_ga.py's summary: stall fractions and generations-to-valid per configuration."""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "benchmarks"))

import bench_fresh_ga  # noqa: E402


def run(config, gens, stalled, stall_fitness=None):
    r = {"config": config, "generations_to_valid": gens, "stalled": stalled}
    if stall_fitness is not None:
        r["stall_fitness"] = stall_fitness
    return r


def test_summary_counts_stalls_and_generations_per_config():
    runs = [
        run("a", 10, False),
        run("a", 30, False),
        run("a", 200, True, 0.54),  # stalled, valid later within the horizon
        run("a", None, True, 0.31),  # never valid
        run("b", 5, False),
    ]
    s = bench_fresh_ga.summarise(runs, horizon=300)
    assert list(s) == ["a", "b"]
    a = s["a"]
    assert (a["runs"], a["stalled"], a["valid_within_horizon"]) == (4, 2, 3)
    assert a["stall_fraction"] == 0.5
    assert (a["gens_to_valid_median"], a["gens_to_valid_p90"], a["gens_to_valid_max"]) == (30.0, 200, 200)
    assert a["stall_fitness"] == [0.31, 0.54]
    b = s["b"]
    assert (b["runs"], b["stalled"], b["stall_fraction"], b["gens_to_valid_p90"]) == (1, 0, 0.0, 5)


def test_summary_of_a_config_that_never_becomes_valid():
    s = bench_fresh_ga.summarise([run("p", None, True, 0.29)], horizon=300)["p"]
    assert s["stall_fraction"] == 1.0 and s["valid_within_horizon"] == 0
    assert s["gens_to_valid_median"] is None and s["gens_to_valid_max"] is None
