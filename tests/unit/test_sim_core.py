"""vs_sim.core: clock, command safety and frames of the simulator, without ROS."""

import numpy as np
import pytest

from vs_interfaces.contract import JOINT_NAMES, W_T_E0
from vs_interfaces.paper import E1_START_C_PSI_M
from vs_interfaces.se3 import se3_to_psi
from vs_sim.core import CommandStatus, SimConfig, Simulator, marker_pose_from_start, parse_command

E1_START = list(E1_START_C_PSI_M)


@pytest.fixture(scope="module")
def lock():
    s = Simulator(SimConfig(clock_mode="lockstep"))
    yield s
    s.close()


@pytest.fixture(scope="module")
def rt():
    s = Simulator(SimConfig(clock_mode="realtime"))
    yield s
    s.close()


def run_lockstep(sim, frames, command):
    """Answer every frame at once with ``command(k)`` (an instant responder); returns frame joint samples."""
    sim.reset()
    out = [sim.joint_sample()]
    for k in range(frames):
        sim.submit_command(sim.time_ns(), [], command(k))
        sim.advance_to_next_frame()
        out.append(sim.joint_sample())
    return out


def test_parse_command():
    v = np.arange(7) * 0.1
    assert parse_command([], v)[0] is CommandStatus.ACCEPTED
    st, qd, _ = parse_command(list(reversed(JOINT_NAMES)), v[::-1])
    assert st is CommandStatus.ACCEPTED
    np.testing.assert_allclose(qd, v)
    assert parse_command([], v[:6])[0] is CommandStatus.WRONG_LENGTH
    assert parse_command(JOINT_NAMES, v[:6])[0] is CommandStatus.WRONG_LENGTH
    assert parse_command(["S1"] * 7, v)[0] is CommandStatus.BAD_NAMES
    assert parse_command([*JOINT_NAMES[:6], "X"], v)[0] is CommandStatus.BAD_NAMES
    st, qd, detail = parse_command([], [0, 0, np.nan, 0, 0, 0, np.inf])
    assert st is CommandStatus.NON_FINITE and np.all(qd == 0) and "nan" in detail


def test_time_grid(lock):
    # the default joint-state rate is the frame rate: one sample per frame, stamped like it
    assert lock.rate == 1200 and lock.steps_per_frame == 40 and lock.steps_per_sample == 40
    assert lock.frame_time_ns(1) == 33_333_333 and lock.frame_time_ns(3) == 100_000_000
    assert lock.step_of(lock.frame_time_ns(7)) == 280
    lock.reset()
    samples = []
    lock.advance_to_next_frame(samples.append)
    assert [s.stamp_ns for s in samples] == [lock.frame_time_ns(1)]
    fast = Simulator(SimConfig(clock_mode="lockstep", joint_state_rate=120.0))  # a user asks for more
    try:
        assert fast.steps_per_sample == 10
        samples = []
        fast.advance_to_next_frame(samples.append)
        assert [s.stamp_ns for s in samples] == [fast.time_ns(n) for n in (10, 20, 30, 40)]
    finally:
        fast.close()
    assert lock.at_frame and samples[-1].stamp_ns == lock.frame_time_ns(1)


def test_starts_still_at_q_e0_with_the_marker_where_asked(lock):
    lock.reset()
    lock.set_marker_pose(marker_pose_from_start(E1_START))
    f0 = lock.render_frame()
    np.testing.assert_allclose(f0.w_T_c.homogeneous, W_T_E0, atol=1e-6)
    np.testing.assert_allclose(se3_to_psi(f0.c_T_m), E1_START, atol=1e-6)
    lock.advance(1200)  # 1 s with no command: held still against gravity
    s = lock.joint_sample()
    assert np.abs(s.q - lock.q_start).max() < 1e-4 and np.abs(s.q_dot).max() < 1e-3
    lock.hide_marker()
    f = lock.render_frame()
    assert f.w_T_m is None and f.c_T_m is None


def test_constant_command_moves_only_that_joint_at_that_speed(lock):
    """Tolerance: after 0.5 s the joint is within 3 % of the command (the PI loop's lag under the changing
    gravity load is about 1 %), the others below 0.005 rad/s and
    within 0.01 rad of their start (dynamic coupling only disturbs them transiently)."""
    v = np.zeros(7)
    v[3] = 0.25
    frames = run_lockstep(lock, 45, lambda k: v)
    late = [s for s in frames if s.stamp_ns > 0.5e9]
    for s in late:
        assert s.q_dot[3] == pytest.approx(0.25, rel=0.03)
        assert np.abs(np.delete(s.q_dot, 3)).max() < 0.005
    others = np.array([np.delete(s.q - lock.q_start, 3) for s in frames])
    assert np.abs(others).max() < 0.01
    # the joint moved by v (t_end - latency), up to the velocity loop's small lag
    t_end = frames[-1].stamp_ns * 1e-9
    assert frames[-1].q[3] - lock.q_start[3] == pytest.approx(0.25 * (t_end - 0.030), abs=0.003)


def test_command_applied_after_the_latency(lock):
    lock.reset()
    v = np.full(7, 0.1)
    assert lock.submit_command(lock.time_ns(), [], v)[0] is CommandStatus.ACCEPTED
    lock.advance(lock.latency_steps)  # 36 steps = 30 ms: not yet applied
    assert np.all(lock.q_dot_d == 0)
    lock.advance(1)
    np.testing.assert_allclose(lock.q_dot_d, v)


def test_lockstep_runs_are_bit_identical(lock):
    rng = np.random.default_rng(5)
    cmds = rng.uniform(-0.2, 0.2, size=(30, 7))
    a = run_lockstep(lock, 30, lambda k: cmds[k])
    fa = lock.render_frame()
    lock.set_marker_pose(marker_pose_from_start(E1_START))
    b = run_lockstep(lock, 30, lambda k: cmds[k])
    other = Simulator(SimConfig())
    try:
        c = run_lockstep(other, 30, lambda k: cmds[k])
        fc = other.render_frame()
    finally:
        other.close()
    for x, y, z in zip(a, b, c):
        assert x.stamp_ns == y.stamp_ns == z.stamp_ns
        assert np.array_equal(x.q, y.q) and np.array_equal(x.q_dot, y.q_dot) and np.array_equal(x.tau, y.tau)
        assert np.array_equal(x.q, z.q) and np.array_equal(x.q_dot, z.q_dot)
    assert np.array_equal(fa.left, fc.left) and np.array_equal(fa.right, fc.right)


def test_stepping_before_the_command_changes_nothing():
    """Lockstep with the overlap (vs-sim steps up to t_k + command_latency while frame k's command is computed, then
    the rest of the frame once it arrives): the same joint samples at every step and the same images as stepping
    the whole frame after the command, also when the commands change every frame."""
    rng = np.random.default_rng(11)
    cmds = rng.uniform(-0.3, 0.3, size=(12, 7))
    runs = []
    for overlap in (False, True):
        sim = Simulator(SimConfig(joint_state_rate=120.0))
        try:
            sim.set_marker_pose(marker_pose_from_start(E1_START))
            samples, frames = [], []
            for k in range(12):
                f = sim.render_frame()
                frames.append((f.left, f.right))
                if overlap:
                    sim.advance_before_command(samples.append)
                    assert sim.step == k * sim.steps_per_frame + sim.overlap_steps
                sim.submit_command(f.stamp_ns, [], cmds[k])
                sim.advance_to_next_frame(samples.append)
                assert sim.at_frame
            runs.append((samples, frames))
        finally:
            sim.close()
    (sa, fa), (sb, fb) = runs
    assert Simulator(SimConfig()).overlap_steps == 36  # 30 ms at 1200 Hz: most of the frame overlaps
    assert len(sa) == len(sb) == 12 * 4
    for x, y in zip(sa, sb):
        assert x.stamp_ns == y.stamp_ns
        assert np.array_equal(x.q, y.q) and np.array_equal(x.q_dot, y.q_dot) and np.array_equal(x.tau, y.tau)
    for (l1, r1), (l2, r2) in zip(fa, fb):
        assert np.array_equal(l1, l2) and np.array_equal(r1, r2)
    assert not np.array_equal(fa[0][0], fa[-1][0])  # the arm moved: the comparison means something


def test_stale_command_stops_the_arm_within_the_timeout(rt):
    """Realtime: a command that is not refreshed is dropped command_timeout after its stamp."""
    rt.reset()
    v = np.zeros(7)
    v[0] = 0.3
    t0 = rt.time_ns()
    rt.submit_command(t0, [], v)
    rt.advance(rt.timeout_steps + 1)  # the step at exactly 100 ms still uses it
    assert rt.joint_sample().q_dot[0] == pytest.approx(0.3, rel=0.05)
    np.testing.assert_allclose(rt.q_dot_d, v)
    rt.advance(1)  # older than 100 ms
    assert np.all(rt.q_dot_d == 0)
    assert rt.stats["stale_stop"] == 1 and rt.events[-1][0] == "stale_command"
    rt.advance(int(0.1 * rt.rate))
    assert abs(rt.joint_sample().q_dot[0]) < 0.01  # stopped 100 ms later


def test_stale_on_arrival_is_replaced_by_zero(rt):
    rt.reset()
    rt.advance(200)
    status, detail = rt.submit_command(rt.time_ns(50), [], np.full(7, 0.2))  # stamped 125 ms ago
    assert status is CommandStatus.STALE and "ms old" in detail
    rt.advance(50)
    assert np.all(rt.q_dot_d == 0) and np.abs(rt.joint_sample().q_dot).max() < 1e-3


def test_nan_command_is_replaced_by_zero_and_wrong_length_rejected(rt):
    rt.reset()
    v = np.full(7, 0.1)
    rt.submit_command(rt.time_ns(), [], v)
    rt.advance(20)
    status, _ = rt.submit_command(rt.time_ns(), [], [np.nan] * 7)
    assert status is CommandStatus.NON_FINITE
    rt.advance(1)
    assert np.all(rt.q_dot_d == 0)
    rt.submit_command(rt.time_ns(), [], v)
    rt.advance(1)
    status, _ = rt.submit_command(rt.time_ns(), [], [0.5] * 6)
    assert status is CommandStatus.WRONG_LENGTH
    rt.advance(1)
    np.testing.assert_allclose(rt.q_dot_d, v)  # the rejected command was not acted upon
    assert rt.stats["non_finite"] == 1 and rt.stats["wrong_length"] == 1


def test_velocity_commands_are_clamped_to_the_limits(rt):
    rt.reset()
    v = np.array([5.0, -5.0, 0, 0, 0, 0, 20.0])
    status, detail = rt.submit_command(rt.time_ns(), [], v)
    assert status is CommandStatus.CLAMPED and "clamped" in detail
    rt.advance(1)
    np.testing.assert_allclose(rt.q_dot_d, [1.0, -1.0, 0, 0, 0, 0, 2 * np.pi])


def test_position_limits_are_respected(rt):
    """W1 driven at 3 rad/s towards its +165° limit glides to a stop inside it."""
    rt.reset()
    v = np.zeros(7)
    v[5] = 3.0
    qmax = -np.inf
    for _ in range(60):  # 2 s, a fresh command every frame
        rt.submit_command(rt.time_ns(), [], v)
        rt.advance_to_next_frame()
        qmax = max(qmax, rt.joint_sample().q[5])
    assert qmax < rt.upper[5] - 0.01
    assert rt.joint_sample().q[5] > rt.upper[5] - 0.05 and abs(rt.joint_sample().q_dot[5]) < 0.05
    assert rt.stats["limit_braking_steps"] > 0


def test_missed_lockstep_answer_applies_zero(lock):
    lock.reset()
    lock.submit_command(lock.time_ns(), [], np.full(7, 0.1))
    lock.advance_to_next_frame()
    lock.missed_command(lock.time_ns())
    lock.advance_to_next_frame()
    assert np.all(lock.q_dot_d == 0) and lock.stats["missed"] >= 1


def test_config_validation():
    with pytest.raises(ValueError, match="clock_mode"):
        SimConfig(clock_mode="fast").validate()
    with pytest.raises(ValueError, match="must divide"):
        SimConfig(physics_rate=1000).validate()  # 30 fps does not divide 1 kHz
    with pytest.raises(ValueError, match="must divide"):
        SimConfig(joint_state_rate=110).validate()
    with pytest.raises(ValueError, match=r"joint_state_rate = 0.5 is outside \[1"):  # the table's range
        SimConfig(joint_state_rate=0.5).validate()
    with pytest.raises(ValueError, match="below command_timeout"):
        SimConfig(command_latency=0.2).validate()
    with pytest.raises(ValueError, match="velocity_limits"):
        SimConfig(velocity_limits=(1.0,) * 6).validate()
    with pytest.raises(ValueError, match="within the joint limits"):
        Simulator(SimConfig(q_start=(0, 3.0, 0, 0, 0, 0, 0)))
