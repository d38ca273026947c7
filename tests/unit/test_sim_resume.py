"""vs_sim.resume: a simulator restored from a snapshot steps on as the one it was taken from (a respawned vs-sim)."""

import numpy as np
import pytest

from vs_interfaces.paper import E1_START_C_PSI_M
from vs_sim import resume
from vs_sim.core import SimConfig, Simulator, marker_pose_from_start

FRAMES_BEFORE, FRAMES_AFTER = 12, 12


def command(k: int) -> list[float]:
    """A command that changes every frame (the amplifier's integral and the queue carry state across frames)."""
    return [0.2 * np.sin(0.3 * k + j) for j in range(7)]


def answer_frames(sim: Simulator, ks, *, answer=lambda k: True) -> list[np.ndarray]:
    """Answer frame k with ``command(k)`` where ``answer(k)`` (else the sim's q̇_d = 0), step to the next frame;
    (q, q̇) at each frame."""
    out = []
    for k in ks:
        if answer(k):
            sim.submit_command(sim.time_ns(), [], command(k))
        else:
            sim.missed_command(sim.time_ns())
        sim.advance_to_next_frame()
        out.append(np.concatenate(sim.world.state()))
    return out


@pytest.fixture
def sims():
    made = [Simulator(SimConfig(clock_mode="lockstep")) for _ in range(2)]
    for s in made:
        s.set_marker_pose(marker_pose_from_start(list(E1_START_C_PSI_M)))
    yield made
    for s in made:
        s.close()


def test_a_restored_simulator_steps_on_as_the_one_it_was_taken_from(sims, tmp_path):
    a, b = sims
    answer_frames(a, range(FRAMES_BEFORE), answer=lambda k: k % 5 != 3)  # a missed frame now and then
    path = tmp_path / "sim_state.json"
    resume.write(path, a.snapshot())
    assert not (tmp_path / "sim_state.json.tmp").exists()
    state = resume.read(path)
    b.restore(state)
    assert b.step == a.step and b.time_ns() == state.frame_stamp_ns == a.time_ns()
    assert np.allclose(b.world.w_T_m.homogeneous, a.world.w_T_m.homogeneous)
    ks = range(FRAMES_BEFORE, FRAMES_BEFORE + FRAMES_AFTER)
    went_on = np.array(answer_frames(a, ks, answer=lambda k: k != 15))
    resumed = np.array(answer_frames(b, ks, answer=lambda k: k != 15))
    assert np.abs(went_on[:, 7:]).max() > 0.05, "the arm did not move: nothing compared"
    np.testing.assert_allclose(resumed, went_on, rtol=0, atol=1e-9)


def test_a_fresh_simulator_is_not_the_resumed_one(sims):
    """The comparison above can fail: a simulator that starts again from q_start does not match."""
    a, b = sims
    answer_frames(a, range(FRAMES_BEFORE))
    b.reset()
    b._step = a.step  # the same sim time, but the start pose and state
    ks = range(FRAMES_BEFORE, FRAMES_BEFORE + 3)
    assert np.abs(np.array(answer_frames(a, ks)) - np.array(answer_frames(b, ks))).max() > 1e-3


def test_a_bad_state_file_is_refused_naming_why(tmp_path):
    path = tmp_path / "s.json"
    path.write_text("{")
    with pytest.raises(ValueError, match="not a vs-sim state"):
        resume.read(path)
    path.write_text('{"version": 99}')
    with pytest.raises(ValueError, match="of version 1"):
        resume.read(path)
