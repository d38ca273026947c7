"""vs_sim's clock-mode decisions, pure Python (no rclpy): the lockstep start gate, the waits for the command
answering a frame and for the marker pose of a frame, the buffer of marker poses, the duration stop, and
the realtime pacer. The node feeds them wall-clock times (``time.monotonic()``), stamps (integer ns) and
what the graph shows; they answer what to do next. The node does the doing (publish, step the simulator).

Lockstep, one frame (docs/ARCHITECTURE.md)::

    gate open -> start() -> [marker at t=0] -> render frame k -> frame_published(t_k)
      -> command(t_k) is REPLY -> (node submits it to the Simulator) -> command_accepted()
         or poll() -> COMMAND_TIMEOUT (the node applies q_dot_d = 0)
      -> (node advances the Simulator to t_{k+1}) -> advanced(t_{k+1}) -> RENDER | WAIT_MARKER | FINISHED
      -> marker(t_{k+1}, pose) answers WAIT_MARKER, or poll() -> MARKER_TIMEOUT (render with the newest)

The node polls at :meth:`LockstepScheduler.deadline` (one timer armed for the next timeout or re-publish),
not periodically.

Until the first command is accepted the command wait is *patient*: it never times out and asks for frame 0
to be re-published every ``republish_period`` (a servo that comes up late still gets its first frame).
"""

from __future__ import annotations

from collections import OrderedDict
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from enum import Enum
from typing import Any

import numpy as np

NS_PER_S = 1_000_000_000


class WaitAction(Enum):
    NONE = "none"
    REPUBLISH = "republish"  # patient wait (start-up): publish the same data again
    TIMEOUT = "timeout"  # give up on this reply


class Match(Enum):
    REPLY = "reply"  # the awaited stamp
    OLD = "old"  # an earlier stamp (a late or duplicate reply): drop
    UNEXPECTED = "unexpected"  # a later stamp, or nothing awaited: drop


class LockstepWait:
    """Waiting for the one reply stamped ``stamp_ns`` (the command answering a frame, the marker pose at a
    frame time). ``patient`` (start-up) waits forever and asks for a re-publish every ``republish_period``;
    otherwise the wait times out after ``timeout`` seconds."""

    def __init__(self, timeout: float, republish_period: float):
        if not (timeout > 0 and republish_period > 0):
            raise ValueError("lockstep timeout and republish period must be > 0 s")
        self.timeout, self.period = float(timeout), float(republish_period)
        self.stamp_ns: int | None = None
        self.last_stamp_ns: int | None = None  # the previous wait's stamp (replies to it are OLD)
        self._since = self._last = 0.0
        self.patient = False

    def start(self, stamp_ns: int, wall_now: float, *, patient: bool = False) -> None:
        self.stamp_ns, self._since, self._last, self.patient = int(stamp_ns), wall_now, wall_now, patient

    @property
    def waiting(self) -> bool:
        return self.stamp_ns is not None

    def restart(self, wall_now: float) -> None:
        """The wait's clocks start again (its timeout and re-publish period count from ``wall_now``)."""
        self._since = self._last = wall_now

    def match(self, stamp_ns: int) -> Match:
        if self.stamp_ns is None:
            old = self.last_stamp_ns is not None and stamp_ns <= self.last_stamp_ns
            return Match.OLD if old else Match.UNEXPECTED
        if stamp_ns == self.stamp_ns:
            return Match.REPLY
        return Match.OLD if stamp_ns < self.stamp_ns else Match.UNEXPECTED

    def done(self) -> None:
        if self.stamp_ns is not None:
            self.last_stamp_ns = self.stamp_ns
        self.stamp_ns = None

    def deadline(self) -> float | None:
        """The wall time at which :meth:`poll` next answers something (None: not waiting)."""
        if self.stamp_ns is None:
            return None
        return self._last + self.period if self.patient else self._since + self.timeout

    def poll(self, wall_now: float) -> WaitAction:
        if self.stamp_ns is None:
            return WaitAction.NONE
        if self.patient:
            if wall_now - self._last >= self.period:
                self._last = wall_now
                return WaitAction.REPUBLISH
            return WaitAction.NONE
        return WaitAction.TIMEOUT if wall_now - self._since >= self.timeout else WaitAction.NONE


class GateState(Enum):
    WAITING = "waiting"
    OPEN = "open"  # the graph settled: start
    TIMED_OUT = "timed_out"  # it did not settle within the timeout: start anyway (and say so)


class StartGate:
    """Lockstep start gate: frame 0 only once every node of ``wait_for_nodes`` is in the graph and every
    subscriber the graph shows is matched, and has stayed so for ``settle`` seconds; after ``timeout``
    seconds of waiting the gate opens anyway (``TIMED_OUT``). The clock starts at the first ``poll``."""

    def __init__(self, settle: float, timeout: float, wait_for_nodes: Iterable[str] = ()):
        self.settle, self.timeout = float(settle), float(timeout)
        self.wait_for_nodes = tuple(wait_for_nodes)
        self.t0: float | None = None
        self._ok_since: float | None = None

    def poll(self, now: float, present_nodes: Iterable[str], graph_settled: Callable[[], bool]) -> GateState:
        """``graph_settled`` is asked only when every awaited node is present (it queries the graph)."""
        if self.t0 is None:
            self.t0 = now
        present = set(present_nodes)
        if all(n in present for n in self.wait_for_nodes) and graph_settled():
            self._ok_since = self._ok_since if self._ok_since is not None else now
        else:
            self._ok_since = None
        if now - self.t0 > self.timeout:
            return GateState.TIMED_OUT
        if self._ok_since is not None and now - self._ok_since >= self.settle:
            return GateState.OPEN
        return GateState.WAITING

    def elapsed(self, now: float) -> float:
        return 0.0 if self.t0 is None else now - self.t0


class DurationStop:
    """``reached(t_ns)`` is True (and stays so) once sim time reaches ``duration`` seconds; 0 = never."""

    def __init__(self, duration: float):
        self.duration = float(duration)
        self.stop_ns = round(self.duration * NS_PER_S) if self.duration > 0 else None
        self.finished = False

    def reached(self, t_ns: int) -> bool:
        if self.stop_ns is None or t_ns < self.stop_ns:
            return False
        self.finished = True
        return True


class MarkerBuffer:
    """Marker poses by stamp (the last ``capacity`` ones, oldest dropped first) and the newest received."""

    def __init__(self, capacity: int = 256):
        self.capacity = int(capacity)
        self._by_stamp: OrderedDict[int, Any] = OrderedDict()
        self.latest: tuple[int, Any] | None = None

    def add(self, stamp_ns: int, pose: Any, *, keep: bool = True) -> None:
        """Remember ``pose`` as the newest; ``keep`` also files it by stamp (lockstep looks it up)."""
        self.latest = (stamp_ns, pose)
        if keep:
            self._by_stamp[stamp_ns] = pose
            while len(self._by_stamp) > self.capacity:
                self._by_stamp.popitem(last=False)

    def at(self, stamp_ns: int) -> Any | None:
        return self._by_stamp.get(stamp_ns)

    def __len__(self) -> int:
        return len(self._by_stamp)


class NextKind(Enum):
    RENDER = "render"  # render and publish the frame at the current sim time (with ``pose``, if given)
    WAIT_MARKER = "wait_marker"  # wait for the marker pose stamped ``stamp_ns`` before rendering
    FINISHED = "finished"  # the duration is reached: stop


@dataclass(frozen=True)
class Next:
    kind: NextKind
    stamp_ns: int
    pose: Any = None  #: RENDER: the marker pose to place first (None: leave the marker as it is)


class ActionKind(Enum):
    REPUBLISH_FRAME = "republish_frame"  # publish the last frame again (start-up: no answer yet)
    COMMAND_TIMEOUT = "command_timeout"  # no answer in time: apply q_dot_d = 0 and advance
    REPUBLISH_CLOCK = "republish_clock"  # publish /clock at ``stamp_ns`` again (start-up marker wait)
    MARKER_TIMEOUT = "marker_timeout"  # no marker pose in time: render with ``pose`` (the newest; None: none)


@dataclass(frozen=True)
class Action:
    kind: ActionKind
    stamp_ns: int
    pose: Any = None


class LockstepScheduler:
    """The lockstep protocol of vs_sim, as decisions (see the module docstring for the order of calls).

    ``topic_marker``: the marker pose comes from a topic and each frame waits for the one stamped like it.
    Counters: ``late_commands`` (answers to an earlier frame, e.g. to the re-published frame 0: harmless).
    """

    def __init__(
        self,
        timeout: float,
        republish_period: float,
        duration: float = 0.0,
        *,
        topic_marker: bool = False,
        markers_kept: int = 256,
    ):
        self.commands = LockstepWait(timeout, republish_period)
        self.marker_wait = LockstepWait(timeout, republish_period)
        self.markers = MarkerBuffer(markers_kept)
        self.stop = DurationStop(duration)
        self.topic_marker = bool(topic_marker)
        self.answered_once = False
        self.late_commands = 0
        self.held = False

    @property
    def finished(self) -> bool:
        return self.stop.finished

    # --- the protocol --------------------------------------------------------------------------------------
    def start(self, now: float, t_ns: int = 0) -> Next:
        """The gate opened: the first frame (t = 0, or ``t_ns`` for a sim going on from a saved state) needs the
        marker pose at its time first (a patient wait), or is rendered."""
        if self.topic_marker:
            self.marker_wait.start(t_ns, now, patient=True)
            return Next(NextKind.WAIT_MARKER, t_ns)
        return Next(NextKind.RENDER, t_ns)

    def frame_published(self, stamp_ns: int, now: float) -> None:
        """Frame ``stamp_ns`` is out: wait for its command (patiently until the first one was accepted)."""
        self.commands.start(stamp_ns, now, patient=not self.answered_once)

    def command(self, stamp_ns: int) -> Match:
        """Classify a command's stamp. REPLY: hand it to the simulator, then ``command_accepted`` (unless the
        simulator rejected it: then the wait goes on). OLD is counted in ``late_commands``."""
        m = self.commands.match(stamp_ns)
        if m is Match.OLD:
            self.late_commands += 1
        return m

    def command_accepted(self) -> None:
        self.answered_once = True
        self.commands.done()

    def advanced(self, t_ns: int, now: float) -> Next:
        """The simulator reached the next frame time ``t_ns``: stop, render, or wait for its marker pose."""
        if self.stop.reached(t_ns):
            return Next(NextKind.FINISHED, t_ns)
        if not self.topic_marker:
            return Next(NextKind.RENDER, t_ns)
        pose = self.markers.at(t_ns)
        if pose is None:
            self.marker_wait.start(t_ns, now)
            return Next(NextKind.WAIT_MARKER, t_ns)
        return Next(NextKind.RENDER, t_ns, pose)

    def marker(self, stamp_ns: int, pose: Any) -> Next | None:
        """A (valid) marker pose arrived: filed by stamp; RENDER when it is the one the frame waits for."""
        self.markers.add(stamp_ns, pose)
        if self.marker_wait.match(stamp_ns) is Match.REPLY and not self.finished:
            self.marker_wait.done()
            return Next(NextKind.RENDER, stamp_ns, pose)
        return None

    def hold(self) -> None:
        """Hold the sim (a node it depends on is gone, e.g. while vs-run respawns it): the waits neither time
        out nor re-publish until ``release``; a reply that still arrives is handled as usual."""
        self.held = True

    def release(self, now: float) -> list[Action]:
        """End a hold: each wait still open restarts its clock at ``now`` and its request goes out again (the
        frame for a respawned recogniser, the clock for a respawned mobile target), as they were missed."""
        if not self.held:
            return []
        self.held = False
        if self.finished:
            return []
        out: list[Action] = []
        for wait, kind in ((self.commands, ActionKind.REPUBLISH_FRAME), (self.marker_wait, ActionKind.REPUBLISH_CLOCK)):
            if wait.stamp_ns is not None:
                wait.restart(now)
                out.append(Action(kind, wait.stamp_ns))
        return out

    def deadline(self) -> float | None:
        """The wall time of the next :meth:`poll` that will answer an action (a timeout or a re-publish), or None
        when nothing can come of polling (no wait open, held, finished): the node arms one timer for it instead
        of polling. Ask again after every call that changes a wait."""
        if self.finished or self.held:
            return None
        times = [t for t in (self.commands.deadline(), self.marker_wait.deadline()) if t is not None]
        return min(times) if times else None

    def poll(self, now: float) -> list[Action]:
        """What the waits ask for now (at :meth:`deadline`, or whenever; nothing while held)."""
        if self.finished or self.held:
            return []
        out: list[Action] = []
        t = self.commands.stamp_ns  # a wait that asks for something is waiting: t is not None then
        act = self.commands.poll(now)
        if act is WaitAction.REPUBLISH and t is not None:
            out.append(Action(ActionKind.REPUBLISH_FRAME, t))
        elif act is WaitAction.TIMEOUT and t is not None:
            self.commands.done()
            return [Action(ActionKind.COMMAND_TIMEOUT, t)]  # the node advances: nothing else this poll
        t = self.marker_wait.stamp_ns
        act = self.marker_wait.poll(now)
        if act is WaitAction.REPUBLISH and t is not None:
            out.append(Action(ActionKind.REPUBLISH_CLOCK, t))
        elif act is WaitAction.TIMEOUT and t is not None:
            self.marker_wait.done()
            latest = self.markers.latest
            out.append(Action(ActionKind.MARKER_TIMEOUT, t, None if latest is None else latest[1]))
        return out


class RealtimePacer:
    """How many physics steps to run now to keep sim time on the wall clock. If the sim falls more than
    ``max_lag`` behind (a slow render, a loaded machine), the lag is dropped: sim time slips rather than
    racing to catch up."""

    def __init__(self, rate: int, max_lag: float = 0.1):
        self.rate, self.max_lag = int(rate), float(max_lag)
        self._wall0: float | None = None
        self.slipped = 0.0  # sim seconds dropped in all (frames never rendered on time: slipped x fps)

    def lateness(self, wall_now: float, step: int) -> float:
        """Seconds the wall clock is past the wall time of sim step ``step`` (after the slips; 0 before start)."""
        if self._wall0 is None:
            return 0.0
        return wall_now - (self._wall0 + step / self.rate)

    def steps_due(self, wall_now: float, step: int) -> int:
        if self._wall0 is None:
            self._wall0 = wall_now - step / self.rate
        target = int(np.floor((wall_now - self._wall0) * self.rate + 1e-6))
        behind = target - step
        if behind > self.max_lag * self.rate:
            slip = (behind - 1) / self.rate
            self._wall0 += slip
            self.slipped += slip
            behind = 1
        return max(0, behind)
