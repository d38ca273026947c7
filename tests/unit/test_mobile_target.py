"""vs_mobile_target's core ``MobileTarget`` with its real PyBullet world (no ROS): placement (Eq. 24),
marker pose (Eq. 25), the turn profile through the robot's own closed loop (Eq. 21-23), odometry against
ground truth, determinism, and the clock rules (fixed steps, backward jump = reset)."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from vs_interfaces.contract import R_T_M, W_T_E0
from vs_mobile_target import settings as target_settings
from vs_mobile_target.profiles import ProfileSpec, reference
from vs_mobile_target.target import NS_PER_S, MobileTarget, MobileTargetConfig, TargetStatus, heading_errors


def frame_ns(k: int) -> int:
    """Frame k of a 30 fps camera, stamped as vs_sim stamps it: round(k·10⁹/30) ns."""
    return (k * NS_PER_S + 15) // 30


FRAME_NS = frame_ns(1)


@pytest.fixture
def make():
    made = []

    def _make(**profile):
        cfg = MobileTargetConfig(profile=ProfileSpec(**{"start_delay": 0.0, **profile}))  # the table's is 20 s
        m = MobileTarget(cfg)
        made.append(m)
        return m

    yield _make
    for m in made:
        m.close()


def _pose(T: pin.SE3) -> np.ndarray:
    return T.homogeneous.copy()


def test_default_placement_is_e3_with_the_sign_fixed(make):
    m = make()
    s = m.advance_to(0)
    assert s.steps == 0 and s.status == TargetStatus.HOLDING
    assert np.allclose(s.w_T_r.translation, [1.938, 0.0, 0.0], atol=1e-9)
    assert np.allclose(s.w_T_m.homogeneous, (s.w_T_r * pin.SE3(R_T_M)).homogeneous)  # Eq. (25)
    e0_T_m = pin.SE3(W_T_E0).inverse() * s.w_T_m
    # the marker sits 1.32 m in front of the initial hand pose, on its optical axis, facing it
    assert np.allclose(e0_T_m.translation, [0.0, 0.0, 1.320], atol=1e-9)
    assert np.allclose(e0_T_m.rotation, np.eye(3), atol=1e-9)


def test_turn_profile_follows_theta_d_from_odometry(make):
    m = make(name="turn", start_delay=1.0)  # a = 8 deg, T = 40 s (Eq. 21)
    theta_d, true, odo, pos = [], [], [], []
    statuses = set()
    for k in range(0, 22 * 30):  # 1 s still + half a period
        s = m.advance_to(frame_ns(k))
        statuses.add(s.status)
        if s.world_ns >= 1 * NS_PER_S:
            theta_d.append(reference(m.config.profile, s.world_ns / NS_PER_S).theta)
            true.append(s.true_heading)
            odo.append(s.odometry.theta)
            pos.append(s.w_T_r.translation.copy())
    assert statuses == {TargetStatus.HOLDING, TargetStatus.MOVING}
    assert max(theta_d) == pytest.approx(math.radians(8.0), abs=1e-4)
    err_true, err_odo = heading_errors(theta_d, true), heading_errors(theta_d, odo)
    # measured 0.11 deg max (the lag θ̇_d·b/(2 kp) of the P loop at the peak rate 1.26 deg/s)
    assert err_true["max_deg"] < 0.2 and err_odo["max_deg"] < 0.2, (err_true, err_odo)
    assert heading_errors(odo, true)["max_deg"] < 0.05  # odometry agrees with ground truth (little slip)
    drift = np.linalg.norm(np.array(pos)[:, :2] - [1.938, 0.0], axis=1)
    assert drift.max() < 2e-3  # turning on the spot
    # the marker turns with the robot about z_R: it stays 300 mm ahead of the robot, 455 mm up
    r_p_m = (s.w_T_r.inverse() * s.w_T_m).translation
    assert np.allclose(r_p_m, R_T_M[:3, 3], atol=1e-9)


def test_still_profile_holds_the_placement(make):
    m = make(name="still")
    s = m.advance_to(10 * NS_PER_S)
    assert s.status == TargetStatus.HOLDING
    assert np.linalg.norm(s.w_T_r.translation[:2] - [1.938, 0.0]) < 1e-4
    assert abs(math.degrees(s.true_heading)) < 1e-3
    assert abs(s.w_T_r.translation[2]) < 1e-4  # resting on the floor


@pytest.mark.parametrize(
    "profile",
    [
        dict(name="line", line_distance=0.2, line_speed=0.1, start_delay=0.5),
        dict(name="circle", circle_radius=0.4, circle_speed=0.1, start_delay=0.5),
    ],
)
def test_line_and_circle_are_tracked_in_the_physical_world(make, profile):
    m = make(**profile)
    w_T_r0 = m.config.w_T_r0
    errs, odo_errs = [], []
    for k in range(0, 8 * 20):
        s = m.advance_to(k * NS_PER_S // 20)
        ref = reference(m.config.profile, s.world_ns / NS_PER_S)
        r0_T_r = w_T_r0.inverse() * s.w_T_r
        errs.append(math.hypot(ref.x - r0_T_r.translation[0], ref.y - r0_T_r.translation[1]))
        odo_errs.append(math.hypot(s.odometry.x - r0_T_r.translation[0], s.odometry.y - r0_T_r.translation[1]))
    assert s.status in (TargetStatus.MOVING, TargetStatus.SATURATED)
    # ground truth follows the reference (measured: line 0.7 mm max; circle 6.6 mm max where its speed jumps
    # from 0 at the start, 0.2 mm at the end)
    rms = np.sqrt(np.mean(np.square(errs)))
    assert max(errs) < 0.01 and rms < 0.003 and errs[-1] < 0.002, (max(errs), rms, errs[-1])
    assert max(odo_errs) < 2e-3, max(odo_errs)  # no noticeable slip
    travelled = np.hypot(*(w_T_r0.inverse() * s.w_T_r).translation[:2])
    assert travelled > 0.05


def test_same_times_give_bit_identical_states_however_they_are_spaced(make):
    kw = dict(name="turn", start_delay=0.2, turn_period=4.0)
    a, b, c = make(**kw), make(**kw), make(**kw)
    for k in range(91):
        sa = a.advance_to(frame_ns(k))
        sb = b.advance_to(frame_ns(k))
        assert np.array_equal(_pose(sa.w_T_m), _pose(sb.w_T_m))
    sc = c.advance_to(frame_ns(90))  # one jump instead of 90 frames
    assert sc.steps == 90 * 40
    assert np.array_equal(_pose(sc.w_T_m), _pose(sa.w_T_m))
    assert np.array_equal(_pose(sc.w_T_r), _pose(sa.w_T_r))
    assert sc.odometry == sa.odometry


@settings(max_examples=200, deadline=None)
@given(st.integers(0, 10**13), st.sampled_from([1200.0, 1000.0, 240.0, 7.0, 1999.0]))
def test_step_times_round_like_vs_sim_and_step_at_inverts_them(t_ns, rate):
    cfg = MobileTargetConfig(physics_rate=rate, control_rate=1.0)
    n = cfg.step_at(t_ns)
    assert cfg.time_of(n) <= t_ns < cfg.time_of(n + 1)
    assert cfg.time_of(n) == (n * NS_PER_S + int(rate) // 2) // int(rate)


def test_state_is_the_last_fixed_step_at_or_before_the_time(make):
    m = make(name="turn", start_delay=0.0)  # 1200 Hz: frame k of 30 fps is exactly step 40 k
    s = m.advance_to(FRAME_NS - 1)
    assert s.world_ns == m.config.time_of(39) and s.steps == 39
    s = m.advance_to(FRAME_NS)  # 33333333 ns
    assert s.stamp_ns == s.world_ns == FRAME_NS and s.steps == 1
    s = m.advance_to(FRAME_NS)  # the same time again: nothing to step, same state
    assert s.steps == 0 and s.status == TargetStatus.MOVING
    assert m.advance_to(frame_ns(3)).world_ns == frame_ns(3) == 100_000_000


def test_backward_clock_resets_and_replays_bit_identically(make):
    fresh, m = make(name="turn", start_delay=0.1, turn_period=2.0), make(name="turn", start_delay=0.1, turn_period=2.0)
    m.advance_to(2 * NS_PER_S)
    s = m.advance_to(NS_PER_S // 2)
    assert s.status == TargetStatus.RESET and "backwards" in s.message and m.resets == 1
    f = fresh.advance_to(NS_PER_S // 2)
    assert np.array_equal(_pose(s.w_T_m), _pose(f.w_T_m)) and s.odometry == f.odometry
    later = m.advance_to(NS_PER_S)
    assert later.status == TargetStatus.MOVING
    assert np.array_equal(_pose(later.w_T_r), _pose(fresh.advance_to(NS_PER_S).w_T_r))


def test_bad_times_are_refused_and_change_nothing(make):
    m = make(name="turn", start_delay=0.0)
    before = m.advance_to(NS_PER_S // 10)
    with pytest.raises(ValueError, match="negative"):
        m.advance_to(-1)
    with pytest.raises(ValueError, match="max_clock_jump"):
        m.advance_to(400 * NS_PER_S)
    assert m.time_ns == NS_PER_S // 10 and m.last_stamp_ns == before.stamp_ns and m.resets == 0
    assert np.array_equal(_pose(m.state().w_T_r), _pose(before.w_T_r))


def test_parameter_table_gives_the_e3_defaults_and_refuses_bad_values():
    cfg = target_settings.build({}).config
    assert cfg.profile.name == "still" and cfg.initial_x == 1.938
    assert cfg.profile.turn_amplitude == pytest.approx(math.radians(8.0)) and cfg.profile.turn_period == 40.0
    assert target_settings.build({"turn_period": 20, "profile": "turn"}).config.profile.turn_period == 20.0  # int ok
    bad = [
        ({"profile": "zigzag"}, "profile = 'zigzag' is unknown"),
        ({"turn_period": -1.0}, "turn_period"),
        ({"turn_period": 0.0}, r"turn_period = 0 is outside \(0, 1e\+06\]"),
        ({"turn_period": "40"}, "turn_period must be a number"),
        ({"initial_x": float("nan")}, "initial_x must be finite"),
        ({"physics_rate": 1200.5}, "physics_rate must be a whole number"),
        ({"control_rate": 700.0}, "control_rate .* must divide"),
        ({"line_speed": 0.0}, "line_speed"),
        ({"no_such": 1.0}, "no_such is unknown"),
        ({"line_distance": 0.0}, "line_distance must not be 0"),
    ]
    for values, match in bad:
        with pytest.raises(ValueError, match=f"^parameter {match}"):
            target_settings.build(values)
