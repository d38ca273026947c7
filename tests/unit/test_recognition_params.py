"""vs_recognition.settings.build: the node's parameter table turns into validated core configurations; a bad
value is refused with a message naming the parameter ("parameter <name> ...")."""

import pytest

from vs_recognition.fitness import FitnessConfig
from vs_recognition.ga import GAConfig
from vs_recognition.params import DEFAULTS, SPECS, markdown_table
from vs_recognition.settings import build


def test_defaults_are_the_cores_defaults():
    s = build({})
    assert s.ga == GAConfig() and s.fitness == FitnessConfig()
    assert s.estimator == "ga" and s.mff == "hand" and s.mff_velocity == "previous"
    assert all(spec.description for spec in SPECS) and len(DEFAULTS) == len(SPECS)
    assert "| `population` | `100` |" in markdown_table()


def test_values_reach_the_configurations():
    s = build(
        {
            "population": 200,
            "seed": 9,
            "estimator": "baseline",
            "mff": False,
            "guide_sigma": 20.0,
            "box_min": [-0.2, -0.2, 0.7, -0.3, -0.3, -0.3],
            "interpolation": "nearest",
        }
    )
    assert s.ga.population == 200 and s.ga.seed == 9 and s.ga.box_min[2] == 0.7
    assert s.fitness.guide_sigmas == (20.0,) and s.fitness.interpolation == "nearest"
    assert s.estimator == "baseline" and s.mff == "off"


@pytest.mark.parametrize(
    "value,mode",
    [(True, "hand"), (False, "off"), ("on", "hand"), ("off", "off"), ("hand", "hand"), ("hand_target", "hand_target")],
)
def test_mff_modes_and_their_boolean_aliases(value, mode):
    assert build({"mff": value}).mff == mode


def test_target_motion_parameters_reach_the_filter():
    s = build({"target_q_linear": 1e-3, "target_sigma_position": 0.005, "target_min_updates": 3})
    assert s.target.q_linear == 1e-3 and s.target.sigma_position == 0.005 and s.target.min_updates == 3


@pytest.mark.parametrize(
    "values,text",
    [
        ({"population": 1}, "population"),
        ({"population": 10.5}, "whole number"),
        ({"estimator": "cnn"}, "estimator"),
        ({"mff": "yes"}, "mff"),
        ({"mff": "hand_and_foot"}, "parameter mff"),
        ({"target_q_linear": 0.0}, "target_q_linear"),
        ({"box_min": [0, 0, 1]}, "box_min needs 6"),
        ({"elite": 100}, "elite"),
        ({"box_min": [0.5, 0, 0.7, 0, 0, 0]}, "box"),
        ({"inner_radii": [0.9, 0.5]}, "inner_radii"),
        ({"no_such": 1}, "no_such is unknown"),
        ({"box_min": [0, 0, 0.2, 0, 0, 0]}, r"box_min\[2\] = 0.2 is outside \(0.2, 10.0\]"),
        ({"box_max": [0.3, 0.3, 1.6, 1.0, 0.3, 0.3]}, r"box_max\[3\] = 1 is outside \(-1.0, 1.0\)"),
        ({"hinge_match": [0.7, 0.3]}, "hinge_match .* must increase"),
        ({"valid_threshold": 2.0}, "valid_threshold"),
    ],
)
def test_bad_values_are_refused_naming_the_parameter(values, text):
    with pytest.raises(ValueError, match=text) as e:
        build(values)
    assert str(e.value).startswith("parameter "), e.value
