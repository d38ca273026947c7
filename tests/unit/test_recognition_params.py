"""vs_recognition.params: the node's parameter table turns into validated core configurations; a bad
value is refused with a message naming the parameter."""
import pytest

from vs_recognition.fitness import FitnessConfig
from vs_recognition.ga import GAConfig
from vs_recognition.params import DEFAULTS, SPECS, markdown_table, to_settings


def test_defaults_are_the_cores_defaults():
    s = to_settings({})
    assert s.ga == GAConfig() and s.fitness == FitnessConfig()
    assert s.estimator == "ga" and s.mff is True and s.mff_velocity == "previous"
    assert all(spec.description for spec in SPECS) and len(DEFAULTS) == len(SPECS)
    assert "| `population` | `100` |" in markdown_table()


def test_values_reach_the_configurations():
    s = to_settings({"population": 200, "seed": 9, "estimator": "baseline", "mff": False, "guide_sigma": 20.0,
                     "box_min": [-0.2, -0.2, 0.7, -0.3, -0.3, -0.3], "interpolation": "nearest"})
    assert s.ga.population == 200 and s.ga.seed == 9 and s.ga.box_min[2] == 0.7
    assert s.fitness.guide_sigmas == (20.0,) and s.fitness.interpolation == "nearest"
    assert s.estimator == "baseline" and s.mff is False


@pytest.mark.parametrize("values,text", [
    ({"population": 1}, "population"), ({"population": 10.5}, "whole number"), ({"estimator": "cnn"}, "estimator"),
    ({"mff": "yes"}, "mff"), ({"box_min": [0, 0, 1]}, "box_min needs 6"), ({"elite": 100}, "elite"),
    ({"box_min": [0.5, 0, 0.7, 0, 0, 0]}, "box"), ({"inner_radii": [0.9, 0.5]}, "inner_radii"),
    ({"no_such": 1}, "unknown parameter"), ({"valid_threshold": 2.0}, "valid_threshold"),
])
def test_bad_values_are_refused_naming_the_parameter(values, text):
    with pytest.raises(ValueError, match=text):
        to_settings(values)
