"""vs_mobile_target without ROS and without PyBullet: the robot's description, differential-drive
kinematics, wheel odometry, motion profiles (Eq. 21) and the controllers (Eq. 22-23, tracker)."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from vs_interfaces.contract import R_T_M
from vs_mobile_target.controller import (
    ControlStatus,
    TrackGains,
    TurnGains,
    WheelController,
    track_twist,
    turn_wheel_speeds,
)
from vs_mobile_target.drive import DriveGeometry, mount_from_urdf, saturate_wheels
from vs_mobile_target.odometry import OdometryEstimate, WheelOdometry, planar_se3
from vs_mobile_target.profiles import ProfileSpec, Reference, leg_duration, reference

GEOM = DriveGeometry.from_urdf()


# --- description ----------------------------------------------------------------------------------------
def test_urdf_gives_the_drive_geometry_and_the_eq_20_mount():
    assert GEOM.wheel_radius == pytest.approx(0.075)
    assert GEOM.track == pytest.approx(0.34)
    mount = mount_from_urdf()
    assert np.allclose(mount.homogeneous, R_T_M, atol=1e-12)  # Eq. (20) in the URDF = the contract's


def test_body_and_wheel_speeds_are_inverse_and_a_spot_turn_has_opposite_wheels():
    v_l, v_r = GEOM.body_to_wheels(0.2, 0.5)
    assert GEOM.wheels_to_body(v_l, v_r) == pytest.approx((0.2, 0.5))
    v_l, v_r = GEOM.body_to_wheels(0.0, 1.0)
    assert v_l == pytest.approx(-v_r) and v_r == pytest.approx(0.17)


def test_saturation_keeps_the_ratio_of_the_wheel_speeds():
    v_l, v_r, sat = saturate_wheels(-0.2, 1.0, 0.5)
    assert sat and v_r == pytest.approx(0.5) and v_l == pytest.approx(-0.1)
    assert saturate_wheels(0.1, -0.3, 0.5) == (0.1, -0.3, False)


# --- odometry -------------------------------------------------------------------------------------------
def _feed(odo, phis, rate=(0.0, 0.0)):
    est = None
    for p in phis:
        est = odo.update(p, rate)
    return est


def test_odometry_straight_line_and_spot_turn():
    odo = WheelOdometry(GEOM)
    odo.update((1.0, -2.0), (0.0, 0.0))  # the first sample only sets the origin
    est = _feed(odo, [(1.0 + k * 0.01, -2.0 + k * 0.01) for k in range(1, 101)])
    assert est.x == pytest.approx(1.0 * GEOM.wheel_radius) and est.y == pytest.approx(0.0, abs=1e-15)
    assert est.theta == 0.0
    odo.reset()
    odo.update((0.0, 0.0), (0.0, 0.0))
    est = _feed(odo, [(-k * 0.01, k * 0.01) for k in range(1, 201)])
    assert est.theta == pytest.approx(2 * 2.0 * GEOM.wheel_radius / GEOM.track)  # r(Δφ_R − Δφ_L)/b
    assert math.hypot(est.x, est.y) < 1e-12  # turning on the spot does not move it


@pytest.mark.parametrize("samples", [1, 7, 1000])
def test_odometry_of_a_constant_curvature_arc_is_exact_for_any_sampling(samples):
    # left wheel 1 rad, right wheel 3 rad: an arc; the exact end pose does not depend on how it was sampled
    r, b = GEOM.wheel_radius, GEOM.track
    s, dth = r * (1.0 + 3.0) / 2, r * (3.0 - 1.0) / b
    expected = pin.exp6(pin.Motion(np.array([s, 0, 0, 0, 0, dth]))).translation
    odo = WheelOdometry(GEOM)
    odo.update((0.0, 0.0), (0.0, 0.0))
    f = np.linspace(0, 1, samples + 1)[1:]
    est = _feed(odo, [(1.0 * a, 3.0 * a) for a in f])
    assert (est.x, est.y) == pytest.approx((expected[0], expected[1]), abs=1e-12)
    assert est.theta == pytest.approx(dth, abs=1e-15)


@settings(max_examples=60, deadline=None)
@given(st.lists(st.tuples(st.floats(-0.3, 0.3), st.floats(-0.3, 0.3)), min_size=1, max_size=40))
def test_odometry_heading_is_the_closed_form_of_the_encoder_counts(steps):
    odo = WheelOdometry(GEOM)
    odo.update((0.0, 0.0), (0.0, 0.0))
    phi = np.cumsum(np.array(steps), axis=0)
    est = _feed(odo, [tuple(p) for p in phi])
    assert est.theta == pytest.approx(GEOM.wheel_radius / GEOM.track * (phi[-1, 1] - phi[-1, 0]), abs=1e-12)
    # each sample is an arc: the distance moved is at most the arc lengths summed
    moved = np.sum(np.abs(np.diff(np.vstack([[0.0, 0.0], phi]), axis=0).mean(axis=1))) * GEOM.wheel_radius
    assert math.hypot(est.x, est.y) <= moved + 1e-12


def test_odometry_twist_from_the_tachometers_and_bad_samples_refused():
    odo = WheelOdometry(GEOM)
    est = odo.update((0.0, 0.0), (2.0, 4.0))
    assert est.v == pytest.approx(3.0 * GEOM.wheel_radius)
    assert est.omega == pytest.approx(2.0 * GEOM.wheel_radius / GEOM.track)
    with pytest.raises(ValueError, match="not finite"):
        odo.update((float("nan"), 0.0), (0.0, 0.0))
    assert planar_se3(1.0, 2.0, math.pi / 2).homogeneous == pytest.approx(
        np.array([[0, -1, 0, 1], [1, 0, 0, 2], [0, 0, 1, 0], [0, 0, 0, 1]]), abs=1e-15
    )


# --- profiles -------------------------------------------------------------------------------------------
def _rate_matches(spec, t, h=1e-6):
    a, b, r = reference(spec, t - h), reference(spec, t + h), reference(spec, t)
    # the body velocities of the reference are the derivatives of its pose
    c, s = math.cos(r.theta), math.sin(r.theta)
    vx = ((b.x - a.x) * c + (b.y - a.y) * s) / (2 * h)
    assert vx == pytest.approx(r.v, abs=1e-6)
    assert (b.theta - a.theta) / (2 * h) == pytest.approx(r.omega, abs=1e-6)


def test_turn_profile_is_eq_21_after_the_start_delay():
    spec = ProfileSpec(name="turn", start_delay=5.0).validate()  # a = 8 deg, T = 40 s
    assert reference(spec, 4.999) == Reference()  # standing still, inactive
    assert reference(spec, 5.0 + 10.0).theta == pytest.approx(math.radians(8.0))  # a quarter period
    assert reference(spec, 5.0 + 30.0).theta == pytest.approx(-math.radians(8.0))
    assert reference(spec, 5.0 + 40.0).theta == pytest.approx(0.0, abs=1e-15)
    assert reference(spec, 5.0).omega == pytest.approx(math.radians(8.0) * 2 * math.pi / 40.0)
    for t in (6.0, 17.3, 44.0):
        _rate_matches(spec, t)
        r = reference(spec, t)
        assert r.active and r.x == r.y == r.v == 0.0


def test_line_profile_goes_back_and_forth_with_a_trapezoidal_speed():
    spec = ProfileSpec(start_delay=0.0, name="line", line_distance=0.4, line_speed=0.1, line_accel=0.5).validate()
    t_leg = leg_duration(0.4, 0.1, 0.5)
    assert t_leg == pytest.approx(0.4 / 0.1 + 0.1 / 0.5)
    ts = np.arange(0.0, 4 * t_leg, 0.001)
    refs = [reference(spec, t) for t in ts]
    xs, vs = np.array([r.x for r in refs]), np.array([r.v for r in refs])
    assert xs.min() == pytest.approx(0.0, abs=1e-9) and xs.max() == pytest.approx(0.4, abs=1e-9)
    assert np.abs(vs).max() == pytest.approx(0.1)
    assert np.abs(np.diff(vs)).max() <= 0.5 * 0.001 + 1e-12  # speed is continuous, |acceleration| <= accel
    mid = reference(spec, t_leg / 2)
    assert (mid.x, mid.v) == pytest.approx((0.2, 0.1))
    back = reference(spec, 1.5 * t_leg)
    assert (back.x, back.v) == pytest.approx((0.2, -0.1))
    assert reference(spec, t_leg).v == pytest.approx(0.0, abs=1e-12)  # at rest at the reversal
    for t in (1.0, 0.1, 5.5, 13.0):
        _rate_matches(spec, t)
    backwards = ProfileSpec(start_delay=0.0, name="line", line_distance=-0.4, line_speed=0.1).validate()
    assert reference(backwards, t_leg / 2).x == pytest.approx(-0.2)
    short = ProfileSpec(start_delay=0.0, name="line", line_distance=0.01, line_speed=1.0, line_accel=0.5).validate()
    t_short = leg_duration(0.01, 1.0, 0.5)  # too short to reach 1 m/s: a triangle
    assert t_short == pytest.approx(2 * math.sqrt(0.01 / 0.5))
    assert reference(short, t_short / 2).v == pytest.approx(0.5 * t_short / 2)
    assert reference(short, t_short).x == pytest.approx(0.01)


@pytest.mark.parametrize("radius,speed", [(0.5, 0.05), (-0.3, 0.1), (0.4, -0.08)])
def test_circle_profile_stays_on_its_circle_tangentially(radius, speed):
    spec = ProfileSpec(start_delay=0.0, name="circle", circle_radius=radius, circle_speed=speed).validate()
    centre = np.array([0.0, radius])
    for t in (0.0, 3.0, 11.0, 40.0):
        r = reference(spec, t)
        assert np.hypot(r.x - centre[0], r.y - centre[1]) == pytest.approx(abs(radius))
        _rate_matches(spec, t + 0.5)
    assert reference(spec, 0.0).theta == 0.0 and reference(spec, 1.0).omega == pytest.approx(speed / radius)


@pytest.mark.parametrize(
    "kw,match",
    [
        ({"name": "spin"}, "profile = 'spin' is unknown"),  # the table's choices
        ({"turn_period": -1.0}, r"turn_period = -1 is outside \(0"),  # the table's range (0 excluded)
        ({"turn_period": 0.0}, r"turn_period = 0 is outside \(0"),
        ({"start_delay": -0.1}, "start_delay"),
        ({"line_speed": 0.0}, "line_speed"),
        ({"line_distance": 0.0}, "line_distance must not be 0"),
        ({"line_accel": 0.0}, "line_accel"),
        ({"circle_radius": 0.0}, "circle_radius"),
        ({"circle_speed": 0.0}, "circle_speed"),
        ({"turn_amplitude": float("nan")}, "finite"),
    ],
)
def test_profile_parameters_are_validated(kw, match):
    with pytest.raises(ValueError, match=match):
        ProfileSpec(**kw).validate()


# --- controllers ----------------------------------------------------------------------------------------
def test_turn_law_is_eq_22_23():
    gains = TurnGains(kp=2.0, kv=0.05)
    ref = Reference(theta=0.1, omega=0.02, active=True)
    odo = OdometryEstimate(0.0, 0.0, 0.04, 0.0, 0.01)
    v_l, v_r = turn_wheel_speeds(ref, odo, gains)
    assert v_r == pytest.approx(2.0 * (0.1 - 0.04) + 0.05 * (0.02 - 0.01))  # Eq. (22)
    assert v_l == -v_r  # Eq. (23)


def test_tracker_gives_the_feed_forward_on_the_reference_and_corrects_errors():
    g = TrackGains()
    on = Reference(x=1.0, y=2.0, theta=0.3, v=0.1, omega=0.2, active=True)
    assert track_twist(on, OdometryEstimate(1.0, 2.0, 0.3, 0.0, 0.0), g) == pytest.approx((0.1, 0.2))
    ahead = Reference(x=0.1, v=0.0, active=True)  # reference 0.1 m ahead: drive forward
    v, w = track_twist(ahead, OdometryEstimate(0.0, 0.0, 0.0, 0.0, 0.0), g)
    assert v == pytest.approx(g.kx * 0.1) and w == 0.0
    rotated = Reference(theta=0.2, active=True)  # heading error: turn towards it, also with v_r = 0
    assert track_twist(rotated, OdometryEstimate(0.0, 0.0, 0.0, 0.0, 0.0), g)[1] > 0.0


def _kinematic_run(spec, start, seconds=30.0, dt=0.01):
    """Ideal unicycle (wheels achieve their command) driven by the controller: the loop without physics."""
    ctl = WheelController(spec.name, GEOM, TurnGains(), TrackGains(), 0.5, 1.0, dt)
    x, y, th = start
    v = w = 0.0
    errs = []
    for k in range(int(seconds / dt)):
        t = k * dt
        ref = reference(spec, t)
        v_l, v_r, _ = ctl.wheel_speeds(ref, OdometryEstimate(x, y, th, v, w))
        v, w = GEOM.wheels_to_body(v_l, v_r)
        step = planar_se3(x, y, th) * pin.exp6(pin.Motion(np.array([v * dt, 0, 0, 0, 0, w * dt])))
        x, y, th = step.translation[0], step.translation[1], th + w * dt
        nxt = reference(spec, t + dt)  # compare with the reference at the time the state is for
        errs.append((math.hypot(nxt.x - x, nxt.y - y), nxt.theta - th))
    return np.array(errs)


@pytest.mark.parametrize(
    "spec,start",
    [
        # standing still, a lateral offset cannot be removed without driving (nonholonomic): along-track only
        (ProfileSpec(start_delay=0.0, name="still"), (0.03, 0.0, 0.0)),
        (ProfileSpec(start_delay=0.0, name="still"), (0.0, 0.0, 0.15)),
        (ProfileSpec(start_delay=0.0, name="line", line_distance=0.5, line_speed=0.05), (0.03, -0.04, 0.15)),
        (
            ProfileSpec(start_delay=0.0, name="line", line_distance=-0.5, line_speed=0.05),  # backwards first
            (0.03, -0.04, 0.15),
        ),
        (ProfileSpec(start_delay=0.0, name="circle", circle_radius=0.5, circle_speed=0.05), (0.03, -0.04, 0.15)),
        (
            ProfileSpec(start_delay=0.0, name="circle", circle_radius=-0.4, circle_speed=-0.05),  # backwards
            (0.03, -0.04, 0.15),
        ),
    ],
)
def test_tracker_closed_loop_converges_forwards_and_backwards(spec, start):
    errs = _kinematic_run(spec.validate(), start=start)
    late = errs[len(errs) // 2 :]
    # converged; a few mm at the line's instantaneous reversals (the command ramp limits the acceleration)
    assert np.sqrt(np.mean(late[:, 0] ** 2)) < 1e-3, f"position error RMS {np.sqrt(np.mean(late[:, 0] ** 2))} m"
    assert np.max(late[:, 0]) < 5e-3, f"position error {np.max(late[:, 0])} m"
    assert np.max(np.abs(late[:, 1])) < 0.02


def test_turn_closed_loop_lags_theta_d_by_about_rate_times_b_over_2kp():
    spec = ProfileSpec(start_delay=0.0, name="turn").validate()
    errs = _kinematic_run(spec, start=(0.0, 0.0, 0.0), seconds=80.0)
    peak_rate = spec.turn_amplitude * 2 * math.pi / spec.turn_period
    predicted = peak_rate * GEOM.track / (2 * TurnGains().kp)
    lag = np.max(np.abs(errs[len(errs) // 4 :, 1]))
    assert lag == pytest.approx(predicted, rel=0.1)
    assert np.max(errs[:, 0]) == 0.0  # on the spot


def test_wheel_command_ramp_and_speed_limit_report_saturation():
    ctl = WheelController("line", GEOM, TurnGains(), TrackGains(), 0.5, 1.0, 0.01)
    far = Reference(x=10.0, active=True)
    here = OdometryEstimate(0.0, 0.0, 0.0, 0.0, 0.0)
    v_l, v_r, status = ctl.wheel_speeds(far, here)
    assert status == ControlStatus.SATURATED and (v_l, v_r) == pytest.approx((0.01, 0.01))  # 1 m/s² · 10 ms
    for _ in range(100):
        v_l, v_r, status = ctl.wheel_speeds(far, here)
    assert (v_l, v_r) == pytest.approx((0.5, 0.5)) and status == ControlStatus.SATURATED
    ctl.reset()
    assert ctl.wheel_speeds(Reference(), here)[2] == ControlStatus.OK
    with pytest.raises(ValueError, match="max_wheel_speed"):
        WheelController("line", GEOM, TurnGains(), TrackGains(), 0.0, 1.0, 0.01)
    with pytest.raises(ValueError, match="turn_kp"):
        TurnGains(kp=0.0).validate()
