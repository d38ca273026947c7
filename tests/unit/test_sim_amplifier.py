"""vs_sim.amplifier: the servo amplifier (Eq. 13), its scaling, anti-windup, and the motor model."""

import numpy as np
import pinocchio as pin
import pytest

from vs_interfaces.kinematics import ARMATURE, Q_E0, ArmKinematics
from vs_sim.amplifier import K_SI_TABLE, K_SP_TABLE, MotorModel, ServoAmplifier, scaled_gains
from vs_sim.core import SimConfig, Simulator
from vs_sim.params import DEFAULT_KI_SCALE, DEFAULT_KP_SCALE

CAPS = np.array([200.0, 200, 80, 80, 15, 15, 10])


def test_gains_keep_table_1_shape_scaled_by_rotor_inertia():
    kp, ki = scaled_gains(ARMATURE)
    np.testing.assert_allclose(kp, DEFAULT_KP_SCALE * K_SP_TABLE * ARMATURE)
    np.testing.assert_allclose(ki, DEFAULT_KI_SCALE * K_SI_TABLE * ARMATURE)
    np.testing.assert_allclose(kp / ARMATURE / (kp[0] / ARMATURE[0]), K_SP_TABLE / K_SP_TABLE[0])
    # explicit-loop stability bound on the bare rotor at the 1200 Hz step (no joint can ring at the step rate)
    assert np.all(kp / 1200.0 / ARMATURE < 1.0)
    with pytest.raises(ValueError, match="kp_scale"):
        scaled_gains(ARMATURE, kp_scale=-1)
    with pytest.raises(ValueError, match="tables need"):
        scaled_gains(ARMATURE, kp_table=[1, 2, 3])


def test_eq13_output_and_preload():
    amp = ServoAmplifier(np.full(7, 10.0), np.full(7, 100.0), CAPS, 0.001)
    tau = amp.torque(np.full(7, 0.1), np.zeros(7))
    np.testing.assert_allclose(tau, 10.0 * 0.1 + 100.0 * 0.1 * 0.001)  # K_SP e + K_SI ∫e dt
    amp.reset(holding_torque=[5.0, -3, 0, 1, 2, 0, 0])
    np.testing.assert_allclose(amp.torque(np.zeros(7), np.zeros(7)), [5.0, -3, 0, 1, 2, 0, 0])
    amp.reset()
    np.testing.assert_allclose(amp.torque(np.zeros(7), np.zeros(7)), 0.0)


def test_output_clamped_and_integral_does_not_wind_up():
    dt = 0.001
    amp = ServoAmplifier(np.full(7, 10.0), np.full(7, 100.0), CAPS, dt)
    for _ in range(5000):  # 5 s of a large, unmet demand (e.g. the joint is blocked)
        tau = amp.torque(np.full(7, 50.0), np.zeros(7))
    np.testing.assert_allclose(tau, CAPS)
    assert np.all(amp.ki * amp.integral <= CAPS + 1e-9)  # the integral term alone never exceeds the cap
    # demand reverses: the output leaves saturation at once instead of unwinding a huge integral
    tau = amp.torque(np.zeros(7), np.full(7, 1.0))
    assert np.all(tau < CAPS)
    naive_integral = 50.0 * 5.0
    assert np.all(amp.integral < 0.1 * naive_integral)


def test_motor_model_adds_the_armature():
    kin = ArmKinematics()
    motor = MotorModel(kin.model, ARMATURE)
    rng = np.random.default_rng(0)
    for _ in range(5):
        q = rng.uniform(kin.lower, kin.upper)
        qd, tau = rng.normal(size=7), rng.normal(size=7) * 5
        tau_j = motor.joint_torque(q, qd, tau)
        # what PyBullet integrates: M q̈ + h = τ_j; the motion must satisfy (M + I_a) q̈ + h = τ
        qdd = pin.aba(kin.model, kin.model.createData(), q, qd, tau_j)
        M = pin.crba(kin.model, kin.model.createData(), q)
        M = np.triu(M) + np.triu(M, 1).T
        h = pin.nonLinearEffects(kin.model, kin.model.createData(), q, qd)
        np.testing.assert_allclose((M + np.diag(ARMATURE)) @ qdd + h, tau, atol=1e-9)
    np.testing.assert_allclose(MotorModel(kin.model, np.zeros(7)).joint_torque(Q_E0, np.zeros(7), tau), tau)
    with pytest.raises(ValueError, match="armature"):
        MotorModel(kin.model, [1.0, 2.0])


def zero_crossings(e, band):
    """Sign changes of e, ignoring excursions inside ±band (hysteresis)."""
    sign, n = 0, 0
    for x in e:
        s = 1 if x > band else (-1 if x < -band else 0)
        if s and sign and s != sign:
            n += 1
        sign = s or sign
    return n


@pytest.fixture(scope="module")
def sim():
    s = Simulator(SimConfig(clock_mode="realtime"))
    yield s
    s.close()


@pytest.mark.parametrize("joint", range(7))
def test_velocity_step_settles_without_oscillation(sim, joint):
    """Step q̇_d on one joint at ʷT_E0: overshoot < 15 %, no ringing (at most 2 sign changes of the error
    outside ±0.5 %: the overshoot and, under a changing gravity load, the small type-1 lag after it),
    within 3 % of the command after 0.25 s. The other joints are disturbed only transiently (dynamic
    coupling), by less than 0.02 rad, and are back at rest after 0.5 s."""
    sim.reset()
    step = 0.3 if joint < 4 else 0.6
    cmd = np.zeros(7)
    cmd[joint] = step
    v, q = [], []
    for n in range(int(0.6 * sim.rate)):
        if n % sim.steps_per_frame == 0:  # a fresh command every frame, as the servo sends them
            sim.submit_command(sim.time_ns(), [], cmd)
        sim.advance(1)
        s = sim.joint_sample()
        v.append(s.q_dot)
        q.append(s.q)
    v, q = np.array(v), np.array(q)
    e = (step - v[:, joint]) / step
    assert v[:, joint].max() < 1.15 * step
    assert zero_crossings(e, 0.005) <= 2
    t = np.arange(1, len(v) + 1) / sim.rate
    assert np.abs(e[t > 0.25]).max() < 0.03
    others = np.delete(np.arange(7), joint)
    assert np.abs(q[:, others] - sim.q_start[others]).max() < 0.02
    assert np.abs(v[t > 0.5][:, others]).max() < 0.01
