"""The rig's calibration (vs_analysis.calibration): the loss in units of the tolerances, the fit picks the
condition nearest the paper's row, the judgement per predicted row (synthetic sweep.json, no processes)."""

from __future__ import annotations

import pytest

from vs_analysis import calibration as cal
from vs_interfaces import paper


def _run(condition: str, axes: dict, seed: int, figures: dict, fbar: float) -> dict:
    he = {"rms_whole": {k: v for k, v in figures.items()}}
    return {"condition": condition, "axes": axes, "seed": seed, "fitness_mean": fbar, "hand_error": he}


def _row(scale: float, fbar_shift: float, period: int = 60, mff: bool = False) -> tuple[dict, float]:
    p = cal.paper_row(period, mff)
    return {k: p[k] * scale for k in ("x", "y", "z", "eps1", "eps2", "eps3")}, p["fbar"] + fbar_shift


def test_the_loss_is_in_units_of_the_tolerances():
    p = cal.paper_row(60, False)
    assert p["fbar"] == paper.TABLE3[(60, False)][0] and p["y"] == paper.TABLE3[(60, False)][2]
    cond = {k: {"mean": v} for k, v in p.items()}
    assert cal.loss(cond, p) == 0.0
    cond = {k: {"mean": v * (1 + cal.RMS_TOL)} for k, v in p.items()} | {"fbar": {"mean": p["fbar"] + cal.FBAR_TOL}}
    assert cal.loss(cond, p) == pytest.approx(1.0)  # every figure at its tolerance
    assert cal.loss(cond | {"x": {"mean": None}}, p) is None


def test_the_fit_picks_the_condition_nearest_the_papers_row():
    runs = []
    for cond, scale, shift in (("f-4", 0.2, -0.1), ("f-8", 0.95, 0.01), ("f-16", 2.0, 0.05)):
        for seed in (1, 2, 3):
            figs, fbar = _row(scale * (1 + 0.01 * seed), shift)
            runs.append(
                _run(cond, {"mff": "off", "nodes.sim.params.rig_mount_frequency": float(cond[2:])}, seed, figs, fbar)
            )
    runs.append(_run("f-4", {}, 4, {}, 0.5) | {"failure": "exit 1"})  # a failed run is left out
    got = cal.fit({"runs": runs})
    assert got["fitted"] == {"nodes.sim.params.rig_mount_frequency": 8.0}
    assert got["conditions"]["f-4"]["seeds"] == [1, 2, 3] and got["loss"] < 1.0 < got["conditions"]["f-4"]["loss"]


def test_judge_marks_the_fitted_row_and_counts_the_predicted_ones_within_tolerance():
    runs = []
    for period in (60, 40, 20):
        for mff in (False, True):
            scale = 1.1 if period != 20 else 1.5  # T = 20 s: RMS 50 % high, outside the tolerance
            figs, fbar = _row(scale, 0.0, period, mff)
            axes = {"mff": "hand" if mff else "off", cal.PERIOD_AXIS: float(period)}
            runs += [_run(f"T{period}-{mff}", axes, s, figs, fbar) for s in (1, 2)]
    e1 = [
        {"condition": c, "axes": {"mff": m}, "seed": s, "settling": {"position_s": p, "orientation_s": o}}
        for c, m, p, o in (("off", "off", 31.0, 29.0), ("on", "hand", 35.0, 10.5))
        for s in (1, 2)
    ]
    got = cal.judge({"runs": runs}, (60.0, False), {"runs": e1})
    fitted = [r for r in got["rows"] if r["fitted"]]
    assert len(fitted) == 1 and fitted[0]["period_s"] == 60.0 and not fitted[0]["mff"]
    assert got["predicted_rows"] == 5 + 2
    # T = 60 MFF, T = 40 both within; T = 20 both outside; E1 without MFF within, with MFF's position outside
    assert got["predicted_within"] == 3 + 1
    e1_on = next(r for r in got["rows"] if r["experiment"] == "e1" and r["mff"])
    assert e1_on["figures"]["settling_position_s"]["within"] is False
    assert e1_on["figures"]["settling_orientation_s"]["within"] is True


def _script(name: str):
    import importlib.util
    from pathlib import Path

    spec = importlib.util.spec_from_file_location(name, Path(__file__).resolve().parents[2] / "scripts" / f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_the_prediction_sweeps_are_valid_sweeps_of_the_fitted_rig(tmp_path):
    import yaml

    from vs_bringup import sweep as sw

    fitted = {"nodes.sim.params.rig_mount_frequency": 8.0, "nodes.sim.params.rig_mount_damping": 0.1}
    files = _script("rig_calibration").prediction_sweeps(fitted)
    for name, doc in files.items():
        f = tmp_path / f"{name}.yaml"
        f.write_text(yaml.safe_dump(doc, sort_keys=False))
        s = sw.load_sweep(f)
        jobs = sw.plan(s, tmp_path / "out")
        assert len(jobs) == (3 * 2 if name.endswith("e2") else 2) * 5  # every row (or E1) with and without MFF
        sets = [j.argv[i + 1] for j in jobs for i, a in enumerate(j.argv) if a == "--set"]
        assert "rig=paper" in sets and "nodes.sim.params.rig_mount_frequency=8.0" in sets
        assert all(j.argv[j.argv.index("--preset") + 1] == "paper" for j in jobs)
    e2 = sw.plan(sw.load_sweep(tmp_path / "rig_prediction_e2.yaml"), tmp_path / "out")
    periods = {a for j in e2 for a in j.argv if a.startswith("goal.period=")}
    assert periods == {"goal.period=60.0", "goal.period=40.0", "goal.period=20.0"}
