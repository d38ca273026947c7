"""vs_servo.joint_matching: which measured q each estimate is answered with (exact frame stamp, a bounded wait,
the nearest /joint_states within the tolerance, or none), without ROS."""

import numpy as np

from vs_servo.joint_matching import Answer, JointStateMatcher

F = 33_333_333  # ns between camera frames
MS = 1_000_000


def q(v: float) -> np.ndarray:
    return np.full(7, v)


def matcher(**kw) -> JointStateMatcher:
    return JointStateMatcher(wait=kw.pop("wait", 0.05), tolerance=kw.pop("tolerance", 0.02), **kw)


def test_exact_frame_state_already_there_answers_at_once():
    m = matcher()
    assert m.add_frame_state(F, q(1.0)) == []
    (a,) = m.add_estimate(F, "est1", now=10.0)
    assert (a.item, a.stamp_ns, a.source) == ("est1", F, "frame") and np.array_equal(a.q, q(1.0))
    assert m.pending is None and m.poll(99.0) == []


def test_estimate_waits_for_its_frame_state():
    m = matcher()
    assert m.add_estimate(F, "est1", now=10.0) == [] and m.pending == "est1"
    assert m.add_frame_state(2 * F, q(2.0)) == []  # another frame's: keeps waiting
    assert m.poll(10.049) == []
    (a,) = m.add_frame_state(F, q(1.0))
    assert a.item == "est1" and a.source == "frame" and np.array_equal(a.q, q(1.0)) and m.pending is None


def test_deadline_is_when_the_waiting_estimate_is_answered():
    """The node arms one timer at ``deadline()`` instead of polling: none while nothing waits."""
    m = matcher(wait=0.05)
    assert m.deadline() is None
    m.add_estimate(F, "est", now=10.0)
    assert m.deadline() == 10.05
    assert m.poll(10.049) == [] and len(m.poll(10.05)) == 1 and m.deadline() is None
    m.add_estimate(2 * F, "est2", now=11.0)
    m.add_frame_state(2 * F, q(1.0))
    assert m.deadline() is None


def test_wait_expires_to_the_nearest_joint_state_within_tolerance():
    m = matcher(wait=0.05, tolerance=0.02)
    for k in range(10):
        m.add_joint_state(F + (k - 5) * 10 * MS, q(k))  # 120 Hz-ish around the frame: nearest is k = 5
    m.add_estimate(F + 3 * MS, "est", now=5.0)
    assert m.poll(5.04) == []
    (a,) = m.poll(5.051)
    assert a.source == "nearest" and np.array_equal(a.q, q(5)) and m.poll(6.0) == []


def test_no_joint_state_within_tolerance_answers_none():
    m = matcher(tolerance=0.02)
    m.add_joint_state(0, q(0.0))
    m.add_estimate(F, "est", now=0.0)  # 33 ms from the only sample: beyond 20 ms
    (a,) = m.poll(1.0)
    assert a == Answer("est", F, None, "none")
    assert matcher().nearest(F) is None  # nothing at all


def test_newer_estimate_supersedes_a_waiting_one_and_it_is_answered_first():
    m = matcher()
    m.add_joint_state(F, q(7.0))
    m.add_frame_state(2 * F, q(2.0))
    assert m.add_estimate(F, "old", now=0.0) == []
    answers = m.add_estimate(2 * F, "new", now=0.001)
    assert [(a.item, a.source) for a in answers] == [("old", "nearest"), ("new", "frame")]
    assert np.array_equal(answers[0].q, q(7.0)) and np.array_equal(answers[1].q, q(2.0))
    # a newer one that must wait itself: the old answered (no joint state), the new one pending
    m2 = matcher()
    m2.add_estimate(F, "a", now=0.0)
    (a,) = m2.add_estimate(2 * F, "b", now=0.0)
    assert a == Answer("a", F, None, "none") and m2.pending == "b"


def test_buffers_are_bounded_and_a_clock_jump_back_clears_the_history():
    m = matcher(frame_states_kept=3, history_s=0.1, tolerance=1.0)
    for k in range(5):
        m.add_frame_state(k * F, q(k))
    assert m.add_estimate(0, "gone", now=0.0) == []  # frame 0 was dropped (only 3 kept)
    assert [a.item for a in m.add_estimate(4 * F, "kept", now=0.0)] == ["gone", "kept"]
    for k in range(10):
        m.add_joint_state(k * 20 * MS, q(k))
    assert np.array_equal(m.nearest(0), q(4))  # older than 0.1 s before the newest: forgotten
    m.add_joint_state(5 * MS, q(-1.0))  # the clock went back: a new run
    assert np.array_equal(m.nearest(180 * MS), q(-1.0))
