"""vs-run --preset: one name sets the paper's (or the suite's) method on every node; an unknown preset is
refused before anything starts (exit 2, naming it)."""

import pytest

from vs_bringup import presets
from vs_bringup import run as vs_run
from vs_bringup import scenario as sc
from vs_recognition.params import SPEC_BY_NAME as REC_SPECS
from vs_servo.params import SPEC_BY_NAME as SERVO_SPECS
from vs_sim.params import SPEC_BY_NAME as SIM_SPECS

NODE_SPECS = {"vs-recognition": REC_SPECS, "vs-servo": SERVO_SPECS, "vs-sim": SIM_SPECS}


def _params(s, exe):
    return [sc.node_params(s, n) for n, spec in s["nodes"].items() if spec["executable"] == exe]


def test_paper_preset_sets_every_node():
    s = sc.load("e2_dynamic", preset="paper", mff=False)
    assert [p["ga_preset"] for p in _params(s, "vs-recognition")] == ["paper"]
    assert [p["on_invalid"] for p in _params(s, "vs-servo")] == ["use"]
    assert [p["wait_for_valid"] for p in _params(s, "vs-servo")] == [True]  # the run starts once the GA has found it
    assert [p["feedforward"] for p in _params(s, "vs-servo")] == ["none"]  # the paper's controller
    assert [p["realistic"] for p in _params(s, "vs-sim")] == [True]
    assert s["mff"] == "off" and s["_preset"] == "paper"
    s = sc.load("e2_dynamic", preset="suite")
    assert [p["ga_preset"] for p in _params(s, "vs-recognition")] == ["suite"]
    assert [p["on_invalid"] for p in _params(s, "vs-servo")] == ["hold"]
    assert [p["realistic"] for p in _params(s, "vs-sim")] == [True]  # paper's cameras: only the method differs
    assert sc.load("e2_dynamic")["_preset"] == ""


def test_set_overrides_the_preset():
    s = sc.load("e2_dynamic", preset="paper", sets=["nodes.servo.params.on_invalid=hold"])
    assert [p["on_invalid"] for p in _params(s, "vs-servo")] == ["hold"]


def test_every_preset_value_is_a_valid_node_parameter():
    for name, by_exe in presets.PRESETS.items():
        for exe, values in by_exe.items():
            for k, v in values.items():
                spec = NODE_SPECS[exe][k]
                assert spec.choices is None or v in spec.choices, (name, exe, k, v)


def test_unknown_preset_is_refused_at_start_naming_it(capsys):
    with pytest.raises(sc.ScenarioError, match="'fast'"):
        sc.load("e2_dynamic", preset="fast")
    assert vs_run.main(["e2_dynamic", "--preset", "fast"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "unknown preset 'fast'" in err[0] and "paper" in err[0]
