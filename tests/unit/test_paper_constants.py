"""The paper's numbers live in vs_interfaces.paper; the scenario YAML (data only) and the node parameter
defaults must agree with them. The YAML keeps its values for readers; this test is what keeps them true."""

from __future__ import annotations

import numpy as np
import pytest
import yaml

from vs_analysis.kinematic_loop import e1_setup, e3_start
from vs_bringup.scenario import builtin_dir
from vs_interfaces import paper
from vs_interfaces.kinematics import ArmKinematics
from vs_mobile_target import params as mobile_params
from vs_servo import params as servo_params
from vs_sim import params as sim_params


def _yaml(name: str) -> dict:
    return yaml.safe_load((builtin_dir() / f"{name}.yaml").read_text())


def _default(specs, name):
    return next(s.default for s in specs if s.name == name)


def test_e1_scenario_uses_the_papers_start_and_goal():
    s = _yaml("e1_step")
    np.testing.assert_allclose(s["start_c_psi_m"], paper.E1_START_C_PSI_M)  # stated once: vs-run passes it on
    np.testing.assert_allclose(s["goal"]["c_psi_m"], paper.E1_GOAL_C_PSI_M)
    np.testing.assert_allclose(s["nodes"]["servo"]["params"]["goal_c_psi_m"], paper.E1_GOAL_C_PSI_M)
    assert s["paper"]["settling_s"] == {k: pytest.approx(v) for k, v in paper.E1_SETTLING_S.items()}


def test_e1_scenario_q_start_is_the_documented_hand_shift():
    """q_start in the YAML is ʷT_E0 moved by E1_HAND_START_SHIFT, solved by the suite's IK."""
    q0, _ = e1_setup(ArmKinematics())
    np.testing.assert_allclose(_yaml("e1_step")["nodes"]["sim"]["params"]["q_start"], q0, atol=1e-5)


def test_e2_scenario_is_eq19():
    s = _yaml("e2_dynamic")
    servo = s["nodes"]["servo"]["params"]
    assert servo["sinusoid_amplitude"] == paper.E2_SINUSOID_AMPLITUDE == s["goal"]["amplitude"]
    assert servo["sinusoid_y"] == paper.E2_SINUSOID_Y == s["goal"]["y"]
    assert servo["sinusoid_z"] == paper.E2_SINUSOID_Z == s["goal"]["z"]
    assert servo["sinusoid_period"] in paper.E2_PERIODS_S and s["goal"]["period"] == servo["sinusoid_period"]
    np.testing.assert_allclose(s["start_c_psi_m"], paper.E2_START_C_PSI_M)  # stated once: vs-run passes it on


def test_e3_scenario_is_eq21_with_the_documented_placement():
    s = _yaml("e3_moving_target")
    mobile = s["nodes"]["mobile"]["params"]
    assert mobile["turn_amplitude_deg"] == paper.E3_TURN_AMPLITUDE_DEG
    assert mobile["turn_period"] == paper.E3_TURN_PERIOD_S
    assert mobile["initial_x"] == paper.E3_INITIAL_X_REACHABLE
    np.testing.assert_allclose(s["goal"]["c_psi_m"], paper.E1_GOAL_C_PSI_M)
    np.testing.assert_allclose(s["nodes"]["servo"]["params"]["goal_c_psi_m"], paper.E1_GOAL_C_PSI_M)


def test_e3_scenario_starts_at_the_derived_pose():
    """E3's ᶜψ_M(0) is what the hand at ʷT_E0 sees of the robot at the paper's x (Eq. 15, 20, 24); q_start keeps that
    relative pose with the robot at the reachable x; the robot waits while the hand converges, then turns."""
    kin = ArmKinematics()
    q0, c_psi_m0 = e3_start(kin)
    s = _yaml("e3_moving_target")
    np.testing.assert_allclose(s["start_c_psi_m"], c_psi_m0, atol=1e-6)
    np.testing.assert_allclose(s["nodes"]["sim"]["params"]["q_start"], q0, atol=1e-5)
    assert c_psi_m0[2] - paper.E1_GOAL_C_PSI_M[2] == pytest.approx(paper.E3_INITIAL_X - paper.E3_INITIAL_X_REACHABLE)
    mobile = s["nodes"]["mobile"]["params"]
    assert 0 < mobile["start_delay"] < s["duration"] - 2 * paper.E3_TURN_PERIOD_S + 1e-9  # two whole turns after it


def test_node_defaults_are_the_papers():
    np.testing.assert_allclose(_default(sim_params.SPECS, "c_psi_m_at_start"), paper.E1_START_C_PSI_M)
    np.testing.assert_allclose(_default(servo_params.SPECS, "goal_c_psi_m"), paper.E1_GOAL_C_PSI_M)
    assert _default(servo_params.SPECS, "sinusoid_amplitude") == paper.E2_SINUSOID_AMPLITUDE
    assert _default(servo_params.SPECS, "sinusoid_y") == paper.E2_SINUSOID_Y
    assert _default(servo_params.SPECS, "sinusoid_z") == paper.E2_SINUSOID_Z
    assert _default(mobile_params.SPECS, "turn_amplitude_deg") == paper.E3_TURN_AMPLITUDE_DEG
    assert _default(mobile_params.SPECS, "turn_period") == paper.E3_TURN_PERIOD_S
    assert _default(mobile_params.SPECS, "initial_x") == paper.E3_INITIAL_X == -paper.E3_INITIAL_X_PRINTED


def test_table3_has_every_condition():
    assert set(paper.TABLE3) == {(int(T), mff) for T in paper.E2_PERIODS_S for mff in (False, True)}
    assert all(len(row) == 7 for row in paper.TABLE3.values())
