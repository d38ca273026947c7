"""vs_sim.settings.build: the node's parameter table -> SimConfig and the node's settings, with clear refusals
(every one "parameter <name> ...")."""

import numpy as np
import pinocchio as pin
import pytest

from vs_interfaces.contract import Q_E0, W_T_E0
from vs_interfaces.paper import E1_START_C_PSI_M
from vs_interfaces.se3 import se3_to_psi
from vs_sim.params import DEFAULTS, REALISTIC_BRIGHTNESS_AMPLITUDE, REALISTIC_NOISE_STD, SPECS
from vs_sim.settings import build


def test_defaults():
    s = build({})
    c = s.config
    assert c.clock_mode == "lockstep" and c.physics_rate == 1200 and c.camera_fps == 30
    assert c.command_latency == 0.030 and c.command_timeout == 0.100
    np.testing.assert_allclose(c.q_start, Q_E0)
    assert not c.effects.active and s.marker_source == "param" and s.marker_from == "c_psi_m_at_start"
    # the default marker is where E1 starts, seen from ʷT_E0
    c_T_m = pin.SE3(np.linalg.inv(W_T_E0) @ s.w_T_m.homogeneous)
    np.testing.assert_allclose(se3_to_psi(c_T_m), E1_START_C_PSI_M, atol=1e-9)
    assert all(spec.description for spec in SPECS) and set(DEFAULTS) == {sp.name for sp in SPECS}


def test_w_T_m_wins_and_realistic_preset():
    s = build({"w_T_m": [2.0, 0.1, 0.5, 0.0, 0.0, 0.0, 1.0], "realistic": True})
    assert s.marker_from == "w_T_m"
    np.testing.assert_allclose(s.w_T_m.translation, [2.0, 0.1, 0.5])
    assert s.config.effects.noise_std == REALISTIC_NOISE_STD
    assert s.config.effects.brightness_amplitude == REALISTIC_BRIGHTNESS_AMPLITUDE
    s = build({"realistic": True, "image_noise_std": 5.0})
    assert s.config.effects.noise_std == 5.0


@pytest.mark.parametrize(
    "values, message",
    [
        ({"clock_mode": "fast"}, "clock_mode"),
        ({"exposure_time": -0.01}, "exposure_time"),
        ({"exposure_time": 0.04}, "exposure_time"),  # longer than a 30 fps frame
        ({"blur_step_px": 0.0}, "blur_step_px"),
        ({"distortion_model": "fisheye"}, "distortion_model"),
        ({"distortion_coeffs": [0.1, 0.0]}, "distortion_coeffs"),
        ({"shot_noise": -1.0}, "shot_noise"),
        ({"right_camera_gain": [1.0, 0.0, 1.0]}, "right_camera_gain"),
        ({"hide_interval": [2.0, 1.0]}, "hide_interval"),
        ({"hide_target": "yellow"}, "hide_target"),
        ({"physics_rate": 1000}, "must divide physics_rate"),
        ({"physics_rate": 1200.5}, "whole number"),
        ({"image_width": -3}, "image_width"),
        ({"q_start": [0.0] * 6}, "q_start needs 7 values"),
        ({"q_start": [0.0, 3.0, 0, 0, 0, 0, 0]}, "outside the joint limits"),
        ({"w_T_m": [1.0, 0.0, 0.5]}, "w_T_m needs 0 or 7 values"),
        ({"w_T_m": [1.0, 0, 0.5, 0, 0, 0, 2.0]}, "not a unit quaternion"),
        ({"c_psi_m_at_start": [0, 0, 1, 0.9, 0.9, 0]}, "c_psi_m_at_start"),
        ({"velocity_limits": [1.0, float("nan"), 1, 1, 1, 1, 1]}, "must be finite"),
        ({"gravity": "yes"}, "true or false"),
        ({"command_latency": 0.2}, "below command_timeout"),
        ({"bogus": 1}, "bogus is unknown"),
    ],
)
def test_refusals_name_the_parameter(values, message):
    with pytest.raises(ValueError, match=message) as e:
        build(values)
    assert str(e.value).startswith("parameter "), e.value


def test_realistic_turns_on_every_camera_imperfection():
    from vs_sim.params import REALISTIC

    c = build({"realistic": True}).config
    assert c.blur.exposure == pytest.approx(1 / 60) and c.distortion == REALISTIC["distortion_coeffs"]
    e = c.effects
    assert e.noise_std > 0 and e.shot_noise > 0 and e.brightness_amplitude > 0
    assert e.camera_gains == ((1.0, 1.0, 1.0), REALISTIC["right_camera_gain"])
    # each one alone, with its own value, overrides the preset; off by default
    c = build({"realistic": True, "exposure_time": 0.005, "distortion_coeffs": [0.01, 0, 0, 0, 0]}).config
    assert c.blur.exposure == 0.005 and c.distortion == (0.01, 0, 0, 0, 0)
    c = build({}).config
    assert not c.blur.active and not any(c.distortion) and not c.effects.active and not c.hide_interval
