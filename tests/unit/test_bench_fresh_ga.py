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


def test_near_is_a_pose_criterion_and_the_summary_counts_it():
    import numpy as np
    import pinocchio as pin

    truth = pin.SE3(pin.rpy.rpyToMatrix(0.1, -0.2, 0.05), np.array([0.0, 0.05, 1.0]))
    assert bench_fresh_ga.near(truth, truth)
    moved = pin.SE3(truth.rotation, truth.translation + np.array([0.0, 0.0, 0.011]))  # 11 mm: beyond 10 mm
    assert not bench_fresh_ga.near(moved, truth)
    turned = pin.SE3(truth.rotation @ pin.exp3(np.array([np.radians(3.5), 0.0, 0.0])), truth.translation)
    assert not bench_fresh_ga.near(turned, truth)
    assert bench_fresh_ga.near(pin.SE3(truth.rotation, truth.translation + np.array([0.009, 0.0, 0.0])), truth)
    runs = [
        {**run("a", 10, False), "generations_to_near": 12},
        {**run("a", None, True, 0.5), "generations_to_near": None},
    ]
    s = bench_fresh_ga.summarise(runs, horizon=300)["a"]
    assert s["near_within_horizon"] == 1 and s["gens_to_near_median"] == 12.0
    assert "near_within_horizon" not in bench_fresh_ga.summarise([run("b", 5, False)], horizon=300)["b"]


def test_a_box_around_the_truth_is_the_start_s_true_psi_plus_minus_the_half_widths():
    import numpy as np
    import pinocchio as pin

    from vs_interfaces.se3 import psi_to_se3
    from vs_recognition import params as rec_params
    from vs_recognition import settings as rec_settings

    psi = np.array([-0.02, 0.03, 0.95, 0.07, -0.12, 0.07])
    p = bench_fresh_ga.config_params("paper_box_near2", psi_to_se3(psi))
    assert "box_around_truth" not in p and "box_around_truth" in bench_fresh_ga.CONFIGS["paper_box_near2"]
    twice = 2 * np.array(rec_params.DEFAULTS["start_half_width"])  # near2: twice the preset paper's half widths
    np.testing.assert_allclose(p["box_min"], psi - twice, atol=1e-6)
    np.testing.assert_allclose(p["box_max"], psi + twice, atol=1e-6)
    settings = rec_settings.build({**p, "seed": 1})  # a valid vs-recognition configuration
    np.testing.assert_allclose(settings.ga.box_min, p["box_min"])
    assert bench_fresh_ga.config_params("paper", pin.SE3.Identity()) == {"ga_preset": "paper"}
    start = bench_fresh_ga.config_params("paper_start_near", psi_to_se3(psi))
    assert start["initial_population"] == "start" and "box_min" not in start  # the whole box is kept
    np.testing.assert_allclose(start["start_c_psi_m"], psi, atol=1e-6)
    ga = rec_settings.build({**start, "seed": 1}).ga
    assert ga.box_min == rec_settings.build({"seed": 1}).ga.box_min
    assert list(ga.start_half_width) == list(rec_params.DEFAULTS["start_half_width"])
    for name in ("paper_box_near", "paper_box_near4", "paper_start_near4", "paper_low_pressure", "paper_one_gene"):
        rec_settings.build({**bench_fresh_ga.config_params(name, psi_to_se3(psi)), "seed": 1})
