"""The parameter tables are the single source: the cores' configs take their defaults and ranges from them, and
the Markdown table each README shows is built from them (the READMEs: tests/docs/test_readme_param_tables.py)."""

import dataclasses
from dataclasses import dataclass

import pytest

from vs_interfaces.params import ParamSpec, from_spec, markdown_table, spec_config, spec_kwargs


def test_markdown_table_shows_defaults_and_constraints():
    specs = (
        ParamSpec("gain", 1.0, "a gain [1/s]", 0.0, 5.0),
        ParamSpec("mode", "a", "a | b", choices=("a", "b")),
        ParamSpec("flag", True, "on"),
        ParamSpec("names", [""], "node names"),
    )
    rows = markdown_table(specs).splitlines()
    assert rows[2] == "| `gain` | `1.0` | in [0.0, 5.0] | a gain [1/s] |"
    assert rows[3] == "| `mode` | `a` | one of a, b | a \\| b |"  # a pipe in a cell is escaped
    assert rows[4] == "| `flag` | `true` |  | on |" and rows[5].startswith('| `names` | `[""]` |')


SPECS = (
    ParamSpec("rate", 100.0, "rate [Hz]", 1.0, 1000.0),
    ParamSpec("image_width", 320, "px", 16, 4096),
    ParamSpec("box", [0.0, 1.0], "box", -1.0, 1.0, length=2),
)


@dataclass(frozen=True)
@spec_config(SPECS)
class _Config:
    name: str
    rate: float = from_spec()
    width: int = from_spec("image_width")
    box: tuple[float, ...] = from_spec()
    extra: float = 0.5

    def __post_init__(self):
        if self.extra > self.rate:
            raise ValueError("extra must not exceed rate")


def test_spec_config_takes_defaults_and_ranges_from_the_table():
    c = _Config("x")
    assert (c.rate, c.width, c.box, c.extra) == (100.0, 320, (0.0, 1.0), 0.5)
    assert _Config("x", rate=50).rate == 50.0 and isinstance(_Config("x", rate=50).rate, float)
    with pytest.raises(ValueError, match=r"_Config: parameter rate = 0.5 is outside \[1.0, 1000.0\]"):
        _Config("x", rate=0.5)
    with pytest.raises(ValueError, match="image_width must be a whole number"):
        _Config("x", width=320.5)
    with pytest.raises(ValueError, match="box needs 2 values"):
        _Config("x", box=(0.0,))
    with pytest.raises(ValueError, match="extra must not exceed rate"):  # the class's own check runs after
        _Config("x", rate=1.0, extra=2.0)
    assert spec_kwargs(_Config, {"rate": 10.0, "image_width": 64, "box": [0.1, 0.2], "other": 1}) == {
        "rate": 10.0,
        "width": 64,
        "box": (0.1, 0.2),
    }
    with pytest.raises(TypeError, match="no parameter 'nope'"):

        @spec_config(SPECS)
        class _Bad:
            x: float = from_spec("nope")


def _configs():
    from vs_mobile_target import params as mobile
    from vs_mobile_target.controller import TrackGains, TurnGains
    from vs_mobile_target.profiles import ProfileSpec
    from vs_mobile_target.target import MobileTargetConfig
    from vs_mobile_target.world import WorldConfig
    from vs_recognition import params as rec
    from vs_recognition.baseline import BaselineConfig
    from vs_recognition.fitness import FitnessConfig
    from vs_recognition.ga import GAConfig
    from vs_recognition.target_motion import TargetMotionConfig
    from vs_servo import params as servo
    from vs_servo.control import ServoParams
    from vs_sim import params as sim
    from vs_sim.core import SimConfig
    from vs_sim.effects import ImageEffects, MotionBlur

    return [
        (ServoParams, servo, ""),
        (SimConfig, sim, ""),
        (ImageEffects, sim, ""),
        (MotionBlur, sim, "blur_"),
        (GAConfig, rec, ""),
        (FitnessConfig, rec, ""),
        (BaselineConfig, rec, "baseline_"),
        (TargetMotionConfig, rec, "target_"),
        (ProfileSpec, mobile, ""),
        (TurnGains, mobile, "turn_"),
        (TrackGains, mobile, "track_"),
        (WorldConfig, mobile, ""),
        (MobileTargetConfig, mobile, ""),
    ]


@pytest.mark.parametrize("cls,module,prefix", _configs(), ids=lambda x: getattr(x, "__name__", str(x)))
def test_core_configs_take_every_parameter_they_hold_from_the_table(cls, module, prefix):
    """A core field named like a parameter must be a ``from_spec()`` field (no second default, no
    second range), and its default is the table's."""
    held = cls.__param_specs__
    assert held, f"{cls.__name__} takes nothing from the table"
    for f in dataclasses.fields(cls):
        if f.default_factory is not dataclasses.MISSING:  # a nested config (MobileTargetConfig.profile)
            continue
        if f.name in module.SPEC_BY_NAME or prefix + f.name in module.SPEC_BY_NAME:
            assert f.name in held, f"{cls.__name__}.{f.name} repeats a parameter: declare it with from_spec()"
        if f.name in held:
            d = held[f.name].default
            assert f.default == (tuple(d) if isinstance(d, list) else d), f.name


def test_start_delay_is_the_same_for_the_core_and_the_node():
    from vs_mobile_target import params, settings
    from vs_mobile_target.profiles import ProfileSpec

    assert ProfileSpec().start_delay == params.DEFAULTS["start_delay"] == settings.build({}).config.profile.start_delay


def test_a_spec_states_the_checks_of_one_value():
    from vs_interfaces.params import check_value

    gain = ParamSpec("gain", 1.0, "a gain", 0.0, 5.0, exclusive_min=True)
    assert gain.constraints == "in (0.0, 5.0]" and check_value(gain, 5) == 5.0
    with pytest.raises(ValueError, match=r"^parameter gain = 0.0 is outside \(0.0, 5.0\]"):
        check_value(gain, 0.0)
    with pytest.raises(ValueError, match=r"^parameter gain = 0 is outside \(0, 5\]"):
        check_value(gain, 0.0, strict=True)
    signed = ParamSpec("distance", 0.3, "signed", -1.0, 1.0, nonzero=True)
    assert signed.constraints == "in [-1.0, 1.0]; not 0" and check_value(signed, -0.5) == -0.5
    with pytest.raises(ValueError, match="^parameter distance must not be 0"):
        check_value(signed, 0)
    rate = ParamSpec("rate", 100.0, "Hz", 1.0, 1e3, whole=True)
    assert check_value(rate, 200) == 200.0 and isinstance(check_value(rate, 200), float)
    with pytest.raises(ValueError, match="^parameter rate must be a whole number"):
        check_value(rate, 200.5)
    radii = ParamSpec("radii", [0.1, 0.9], "from, to", 0.0, 1.0, length=2, increasing=True)
    assert radii.constraints == "each in [0.0, 1.0]; increasing; 2 values"
    with pytest.raises(ValueError, match=r"^parameter radii = \[0.5, 0.5\] must increase"):
        check_value(radii, [0.5, 0.5])
    box = ParamSpec(
        "box", [0.0, 1.0, 0.0], "x, z, eps", (-1.0, 0.2, -1.0), (1.0, 9.0, 1.0), length=3,
        exclusive_min=(False, True, True), exclusive_max=(False, False, True),
    )  # fmt: skip
    assert box.constraints == "in [-1.0, 1.0], (0.2, 9.0], (-1.0, 1.0); 3 values"
    assert check_value(box, [-1.0, 9.0, 0.99]) == [-1.0, 9.0, 0.99]
    for bad, element in (([0, 0.2, 0], r"box\[1\] = 0.2 is outside \(0.2, 9.0\]"), ([0, 1, 1], r"box\[2\] = 1")):
        with pytest.raises(ValueError, match=f"^parameter {element}"):
            check_value(box, bad)
    with pytest.raises(ValueError, match="per-element bounds need one fixed length"):
        ParamSpec("bad", [0.0], "x", (0.0, 1.0), 2.0, lengths=(1, 2))


def test_resolve_and_the_one_error_format():
    from vs_interfaces.params import parameter_errors, resolve

    assert resolve(SPECS, {"rate": 5}) == {"rate": 5.0, "image_width": 320, "box": [0.0, 1.0]}
    with pytest.raises(ValueError, match="^parameter nope is unknown"):
        resolve(SPECS, {"nope": 1})
    with pytest.raises(ValueError, match=r"^parameter extra must not exceed rate$"), parameter_errors():
        _Config("x", rate=1.0, extra=2.0)  # a core's check across fields, in the tables' format
