"""vs_servo's goals (constant, Eq. 19 sinusoid, topic) and parameter table."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from vs_interfaces import se3
from vs_servo import params, settings
from vs_servo.goals import ConstantGoal, SinusoidGoal, TopicGoal, make_goal


def test_constant_goal_is_the_e1_goal_with_zero_rate():
    g = make_goal("constant", c_psi_m=params.E1_GOAL_C_PSI_M).sample(12.3)
    assert np.allclose(g.cd_T_m.translation, [0.0, 0.010, 0.900])
    assert np.allclose(g.cd_T_m.rotation, np.eye(3))
    assert np.array_equal(g.cd_T_m_dot, np.zeros((4, 4)))
    with pytest.raises(ValueError, match="goal_c_psi_m"):
        ConstantGoal([0, 0, 1, 0.9, 0.9, 0.0])


def test_sinusoid_goal_eq_19_and_its_rate():
    g = SinusoidGoal(amplitude=0.1, period=20.0, y=0.07, z=1.3, start_time=5.0)
    s = g.sample(5.0 + 5.0)  # a quarter period: x = A
    assert np.allclose(s.cd_T_m.translation, [0.1, 0.07, 1.3])
    assert np.allclose(s.cd_T_m.rotation, np.eye(3))
    for t in (6.0, 9.0, 17.5):
        h = 1e-6
        numeric = (g.sample(t + h).cd_T_m.homogeneous - g.sample(t - h).cd_T_m.homogeneous) / (2 * h)
        assert np.allclose(g.sample(t).cd_T_m_dot, numeric, atol=1e-7)
    before = g.sample(1.0)  # before the start: the t = 0 pose, still
    assert np.allclose(before.cd_T_m.translation, [0.0, 0.07, 1.3]) and not before.cd_T_m_dot.any()
    with pytest.raises(ValueError):
        SinusoidGoal(period=0.0)


def test_topic_goal_waits_then_holds_the_latest_with_a_finite_difference_rate():
    g = TopicGoal(max_gap=0.2)
    assert g.sample(0.0) is None
    g.update(se3.psi_to_se3([0.0, 0.01, 0.9, 0, 0, 0]), 1.0)
    assert np.allclose(g.sample(1.0).cd_T_m.translation, [0.0, 0.01, 0.9])
    assert not g.sample(1.0).cd_T_m_dot.any()
    g.update(se3.psi_to_se3([0.002, 0.01, 0.9, 0, 0, 0]), 1.1)
    s = g.sample(1.15)
    assert np.isclose(s.cd_T_m_dot[0, 3], 0.02) and np.isclose(s.cd_T_m.translation[0], 0.002)
    assert not g.sample(2.0).cd_T_m_dot.any()  # stale: no rate any more
    g.update(pin.SE3.Identity() * se3.psi_to_se3([0.5, 0.01, 0.9, 0, 0, 0]), 5.0)  # after a long gap
    assert not g.sample(5.0).cd_T_m_dot.any()


def test_settings_are_built_from_the_table_with_one_error_format():
    s = settings.build({})
    assert s.values["goal_c_psi_m"] == list(params.E1_GOAL_C_PSI_M) and s.params.k_pp == params.DEFAULTS["k_pp"]
    np.testing.assert_allclose(s.goal.cd_T_m.translation, params.E1_GOAL_C_PSI_M[:3])
    for values, match in [
        ({"k_pp": -0.1}, "k_pp"),
        ({"goal_mode": "circle"}, "goal_mode"),
        ({"goal_c_psi_m": [0.0, 0.9]}, "goal_c_psi_m needs 6"),
        ({"damping": float("nan")}, "damping must be finite"),
        ({"null_space_activation": 1.0}, r"null_space_activation = 1.0 is outside \[0.0, 1.0\)"),
        ({"singularity_slowdown": 20.0, "singularity_stop": 18.0}, "singularity_stop .* greater than"),
        ({"k_pd": 1.0}, "k_pd is unknown"),
    ]:
        with pytest.raises(ValueError, match=rf"^parameter {match}"):
            settings.build(values)
    for spec in params.SPECS:
        assert spec.description and spec.name in params.DEFAULTS


def test_core_defaults_are_the_parameter_table_defaults():
    import dataclasses

    from vs_servo.control import ServoParams

    for f in dataclasses.fields(ServoParams):
        if f.name in ("q_lower", "q_upper", "q_dot_max"):
            continue
        assert f.default == params.DEFAULTS[f.name], f.name
