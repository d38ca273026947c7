"""vs_sim.lockstep: the lockstep protocol's decisions (start gate, command and marker waits, marker buffer,
duration stop) and the realtime pacer, driven with hand-made wall times and stamps, without ROS."""

import pytest

from vs_sim.lockstep import (
    Action,
    ActionKind,
    DurationStop,
    GateState,
    LockstepScheduler,
    LockstepWait,
    MarkerBuffer,
    Match,
    Next,
    NextKind,
    RealtimePacer,
    StartGate,
    WaitAction,
)

FRAME = 33_333_333  # ns between frames at 30 fps


def test_lockstep_wait():
    w = LockstepWait(timeout=1.0, republish_period=0.5)
    assert w.match(0) is Match.UNEXPECTED and w.poll(0.0) is WaitAction.NONE
    w.start(0, 10.0, patient=True)
    assert w.poll(10.4) is WaitAction.NONE and w.poll(10.5) is WaitAction.REPUBLISH
    assert w.poll(10.6) is WaitAction.NONE and w.poll(11.0) is WaitAction.REPUBLISH
    assert w.poll(1000.0) is WaitAction.REPUBLISH  # patient: never times out
    assert w.match(0) is Match.REPLY
    w.start(33_333_333, 20.0)
    assert w.match(0) is Match.OLD and w.match(66_666_667) is Match.UNEXPECTED
    assert w.poll(20.9) is WaitAction.NONE and w.poll(21.0) is WaitAction.TIMEOUT
    w.done()
    assert not w.waiting and w.poll(30.0) is WaitAction.NONE
    # between waits, replies to the finished wait (or earlier) are OLD, later ones UNEXPECTED
    assert w.match(33_333_333) is Match.OLD and w.match(0) is Match.OLD
    assert w.match(66_666_667) is Match.UNEXPECTED


def test_lockstep_wait_refuses_non_positive_periods():
    with pytest.raises(ValueError, match="> 0 s"):
        LockstepWait(timeout=0.0, republish_period=1.0)
    with pytest.raises(ValueError, match="> 0 s"):
        LockstepWait(timeout=1.0, republish_period=-1.0)


def test_realtime_pacer():
    p = RealtimePacer(1200, max_lag=0.1)
    assert p.steps_due(100.0, 0) == 0
    assert p.steps_due(100.01, 0) == 12
    assert p.steps_due(100.02, 12) == 12
    assert p.steps_due(105.0, 24) == 1 and p.slipped > 4.8  # far behind: slip, do not race
    assert p.steps_due(105.01, 25) == 12


def test_realtime_pacer_lateness_counts_from_the_wall_time_of_a_step():
    p = RealtimePacer(1200, max_lag=0.1)
    assert p.lateness(50.0, 0) == 0.0  # not started
    p.steps_due(100.0, 0)
    assert p.lateness(100.05, 40) == pytest.approx(0.05 - 40 / 1200)  # step 40 was due at 100.0333 s
    assert p.lateness(100.0, 40) < 0  # early
    p.steps_due(105.0, 40)  # 4.97 s behind: slipped; the step just run is on time again
    assert p.lateness(105.0, 41) == pytest.approx(0.0, abs=1e-9)


# --- start gate ------------------------------------------------------------------------------------------
def test_start_gate_opens_after_the_graph_stayed_settled():
    g = StartGate(settle=0.5, timeout=20.0, wait_for_nodes=("vs_servo", "vs_record"))
    settled = [True]
    asked = []

    def graph_settled():
        asked.append(1)
        return settled[0]

    assert g.poll(100.0, ["vs_sim", "vs_servo"], graph_settled) is GateState.WAITING
    assert not asked  # the graph is not queried while an awaited node is missing
    assert g.poll(100.1, ["vs_sim", "vs_servo", "vs_record"], graph_settled) is GateState.WAITING
    assert g.poll(100.5, ["vs_sim", "vs_servo", "vs_record"], graph_settled) is GateState.WAITING  # 0.4 s
    settled[0] = False  # a subscriber appeared that is not matched yet: the settle period starts again
    assert g.poll(100.55, ["vs_sim", "vs_servo", "vs_record"], graph_settled) is GateState.WAITING
    settled[0] = True
    assert g.poll(100.6, ["vs_servo", "vs_record"], graph_settled) is GateState.WAITING
    assert g.poll(101.09, ["vs_servo", "vs_record"], graph_settled) is GateState.WAITING
    assert g.poll(101.1, ["vs_servo", "vs_record"], graph_settled) is GateState.OPEN
    assert g.elapsed(101.1) == pytest.approx(1.1)


def test_start_gate_times_out():
    g = StartGate(settle=0.5, timeout=2.0, wait_for_nodes=("vs_servo",))
    assert g.elapsed(5.0) == 0.0  # not polled yet
    assert g.poll(10.0, [], lambda: True) is GateState.WAITING
    assert g.poll(12.0, [], lambda: True) is GateState.WAITING  # exactly the timeout: not yet
    assert g.poll(12.01, [], lambda: True) is GateState.TIMED_OUT


def test_start_gate_without_nodes_waits_only_for_matching():
    g = StartGate(settle=0.0, timeout=2.0)
    assert g.poll(1.0, [], lambda: False) is GateState.WAITING
    assert g.poll(1.1, [], lambda: True) is GateState.OPEN


# --- marker buffer and duration ---------------------------------------------------------------------------
def test_marker_buffer_keeps_the_newest_capacity_stamps():
    b = MarkerBuffer(capacity=3)
    assert b.latest is None and b.at(0) is None
    for k in range(5):
        b.add(k * FRAME, f"pose{k}")
    assert len(b) == 3 and b.at(0) is None and b.at(FRAME) is None and b.at(2 * FRAME) == "pose2"
    assert b.latest == (4 * FRAME, "pose4")
    b.add(9, "loose", keep=False)  # realtime: only the newest matters
    assert b.latest == (9, "loose") and b.at(9) is None and len(b) == 3


def test_duration_stop():
    d = DurationStop(1.0)
    assert not d.reached(999_999_999) and not d.finished
    assert d.reached(1_000_000_000) and d.finished
    never = DurationStop(0.0)
    assert not never.reached(10**15) and not never.finished


# --- the scheduler ---------------------------------------------------------------------------------------
def test_scheduler_still_marker_frames_commands_and_timeouts():
    s = LockstepScheduler(timeout=1.0, republish_period=0.5, duration=0.0)
    assert s.start(0.0) == Next(NextKind.RENDER, 0)
    s.frame_published(0, 0.0)
    # start-up: patient, frame 0 re-published until the first answer, never a timeout
    assert s.poll(0.4) == [] and s.poll(0.5) == [Action(ActionKind.REPUBLISH_FRAME, 0)]
    assert s.poll(100.0) == [Action(ActionKind.REPUBLISH_FRAME, 0)]
    assert s.command(FRAME) is Match.UNEXPECTED
    assert s.command(0) is Match.REPLY
    s.command_accepted()
    assert s.command(0) is Match.OLD and s.late_commands == 1  # a second answer to the re-sent frame 0
    assert s.advanced(FRAME, 101.0) == Next(NextKind.RENDER, FRAME)
    s.frame_published(FRAME, 101.0)
    # after the first answer: impatient, a missing answer times out once
    assert s.poll(101.99) == [] and s.poll(102.0) == [Action(ActionKind.COMMAND_TIMEOUT, FRAME)]
    assert s.poll(200.0) == []
    assert s.command(FRAME) is Match.OLD and s.late_commands == 2  # the answer came too late


def test_scheduler_rejected_command_keeps_waiting():
    s = LockstepScheduler(timeout=1.0, republish_period=0.5)
    s.start(0.0)
    s.frame_published(0, 0.0)
    assert s.command(0) is Match.REPLY  # the simulator rejects it (wrong length): no command_accepted()
    assert s.command(0) is Match.REPLY and s.poll(0.5) == [Action(ActionKind.REPUBLISH_FRAME, 0)]


def test_scheduler_duration_stop():
    s = LockstepScheduler(timeout=1.0, republish_period=0.5, duration=2 * FRAME * 1e-9)
    s.start(0.0)
    s.frame_published(0, 0.0)
    s.command(0)
    s.command_accepted()
    assert s.advanced(FRAME, 0.1).kind is NextKind.RENDER
    s.frame_published(FRAME, 0.1)
    s.command(FRAME)
    s.command_accepted()
    assert s.advanced(2 * FRAME, 0.2) == Next(NextKind.FINISHED, 2 * FRAME) and s.finished
    assert s.poll(50.0) == []


def test_scheduler_topic_marker_waits_for_the_pose_of_each_frame():
    s = LockstepScheduler(timeout=1.0, republish_period=0.5, topic_marker=True)
    assert s.start(0.0) == Next(NextKind.WAIT_MARKER, 0)
    # start-up: the marker wait is patient too and asks for /clock at 0 again
    assert s.poll(0.5) == [Action(ActionKind.REPUBLISH_CLOCK, 0)] and s.poll(60.0) != []
    assert s.marker(FRAME, "m1") is None  # not the one awaited: filed for later
    assert s.marker(0, "m0") == Next(NextKind.RENDER, 0, "m0")
    s.frame_published(0, 61.0)
    s.command(0)
    s.command_accepted()
    assert s.advanced(FRAME, 61.1) == Next(NextKind.RENDER, FRAME, "m1")  # it came early: no wait
    s.frame_published(FRAME, 61.1)
    s.command(FRAME)
    s.command_accepted()
    assert s.advanced(2 * FRAME, 61.2) == Next(NextKind.WAIT_MARKER, 2 * FRAME)
    assert s.poll(62.1) == []
    # render with the pose received last (m0: it came after m1), as the node did before
    assert s.poll(62.2) == [Action(ActionKind.MARKER_TIMEOUT, 2 * FRAME, "m0")]
    assert s.marker(2 * FRAME, "late") is None  # too late: filed, nothing rendered twice


def test_scheduler_hold_stops_the_timeouts_and_release_asks_again():
    """A hold (vs-run respawning a node): no timeout and no re-publish however long it lasts; the release
    re-publishes the frame still awaited and its timeout counts from the release; a reply during the hold is
    handled as usual."""
    s = LockstepScheduler(timeout=1.0, republish_period=0.5)
    s.start(0.0)
    s.frame_published(0, 0.0)
    s.command(0)
    s.command_accepted()
    s.advanced(FRAME, 0.1)
    s.frame_published(FRAME, 0.1)
    s.hold()
    assert s.held and s.poll(0.5) == [] and s.poll(1000.0) == []
    assert s.release(1000.0) == [Action(ActionKind.REPUBLISH_FRAME, FRAME)] and not s.held
    assert s.release(1000.0) == []  # not held: nothing
    assert s.poll(1000.99) == [] and s.poll(1001.0) == [Action(ActionKind.COMMAND_TIMEOUT, FRAME)]
    # a reply that still arrives while held is accepted (the sim advances; the next wait is held too)
    s.frame_published(2 * FRAME, 1001.1)
    s.hold()
    assert s.command(2 * FRAME) is Match.REPLY
    s.command_accepted()
    assert s.advanced(3 * FRAME, 1001.2) == Next(NextKind.RENDER, 3 * FRAME)
    s.frame_published(3 * FRAME, 1001.2)
    assert s.poll(5000.0) == []
    assert s.release(5000.0) == [Action(ActionKind.REPUBLISH_FRAME, 3 * FRAME)]


def test_scheduler_release_re_sends_the_clock_a_marker_wait_needs():
    s = LockstepScheduler(timeout=1.0, republish_period=0.5, topic_marker=True)
    s.start(0.0)
    s.marker(0, "m0")
    s.frame_published(0, 0.0)
    s.command(0)
    s.command_accepted()
    assert s.advanced(FRAME, 0.1) == Next(NextKind.WAIT_MARKER, FRAME)
    s.hold()
    assert s.poll(100.0) == []
    assert s.release(100.0) == [Action(ActionKind.REPUBLISH_CLOCK, FRAME)]
    assert s.poll(100.5) == [] and s.poll(101.0) == [Action(ActionKind.MARKER_TIMEOUT, FRAME, "m0")]
    s.stop.finished = True
    s.hold()
    assert s.release(200.0) == []  # finished: nothing to ask for


def test_scheduler_deadline_is_when_poll_next_answers():
    """The node arms one timer at ``deadline()`` instead of polling: polling just before it answers nothing, at it
    answers the action; no deadline while nothing is awaited, held or finished."""
    s = LockstepScheduler(timeout=1.0, republish_period=0.5, topic_marker=True)
    assert s.deadline() is None
    s.start(10.0)  # patient marker wait at t = 0: the re-publish period
    assert s.deadline() == 10.5
    assert s.poll(10.49) == [] and s.poll(10.5) == [Action(ActionKind.REPUBLISH_CLOCK, 0)]
    assert s.deadline() == 11.0  # the next re-publish
    s.marker(0, "m0")
    assert s.deadline() is None
    s.frame_published(0, 11.2)  # patient command wait (no answer yet)
    assert s.deadline() == pytest.approx(11.7)
    s.command(0)
    s.command_accepted()
    assert s.deadline() is None
    assert s.advanced(FRAME, 12.0) == Next(NextKind.WAIT_MARKER, FRAME)
    assert s.deadline() == 13.0  # impatient: the timeout
    s.marker(FRAME, "m1")
    s.frame_published(FRAME, 12.1)
    assert s.deadline() == pytest.approx(13.1)
    assert s.poll(13.09) == [] and s.poll(13.1) == [Action(ActionKind.COMMAND_TIMEOUT, FRAME)]
    assert s.deadline() is None
    s.frame_published(2 * FRAME, 14.0)
    s.hold()
    assert s.deadline() is None
    s.release(20.0)
    assert s.deadline() == 21.0
    s.stop.finished = True
    assert s.deadline() is None
