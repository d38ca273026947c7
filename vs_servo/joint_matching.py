"""Which measured joint angles q a pose estimate is answered with, pure Python (no rclpy).

Every control cycle needs the q of the camera frame the estimate was made from (ʷR_C and ʷJ_C come from
its forward kinematics). ``JointStateMatcher`` pairs them by stamp (integer ns, compared, never computed):

1. the frame joint state stamped exactly like the estimate (vs_sim publishes one per camera frame);
2. if it has not arrived, the estimate waits up to ``wait`` seconds of wall clock (in lockstep sim time stands
   still until the servo answers) — or until a newer estimate supersedes it;
3. then the ``/joint_states`` sample nearest in stamp within ``tolerance`` seconds;
4. else none: the node answers q̇_d = 0 (WAITING).

The node feeds it messages already checked (``vs_interfaces.plausibility``), answers each ``Answer`` it hands
back, in order, and arms one timer at :meth:`JointStateMatcher.deadline`.
"""

from __future__ import annotations

from collections import OrderedDict, deque
from dataclasses import dataclass
from typing import Any

import numpy as np

NS_PER_S = 1_000_000_000


@dataclass(frozen=True)
class Answer:
    """Answer ``item`` (an estimate) with joint angles ``q``; ``q is None``: no joint state for it."""

    item: Any
    stamp_ns: int
    q: np.ndarray | None
    source: str  #: "frame" (exact stamp), "nearest" (/joint_states fallback) or "none"


class JointStateMatcher:
    def __init__(self, wait: float, tolerance: float, *, frame_states_kept: int = 120, history_s: float = 1.0):
        self.wait = float(wait)
        self.tolerance_ns = float(tolerance) * NS_PER_S
        self.frame_states_kept = int(frame_states_kept)
        self.history_ns = float(history_s) * NS_PER_S
        self._frames: OrderedDict[int, np.ndarray] = OrderedDict()  # stamp ns -> q (frame joint states)
        self._history: deque[tuple[int, np.ndarray]] = deque()  # (stamp ns, q) from /joint_states
        self._pending: tuple[int, Any, float] | None = None  # (stamp ns, estimate, wall time it came)

    @property
    def pending(self) -> Any | None:
        return None if self._pending is None else self._pending[1]

    def add_frame_state(self, stamp_ns: int, q: np.ndarray) -> list[Answer]:
        """A frame joint state: remembered by stamp; answers the estimate waiting for exactly this stamp."""
        self._frames[stamp_ns] = q
        while len(self._frames) > self.frame_states_kept:
            self._frames.popitem(last=False)
        if self._pending is not None and self._pending[0] == stamp_ns:
            _, item, _ = self._pending
            self._pending = None
            return [Answer(item, stamp_ns, q, "frame")]
        return []

    def add_joint_state(self, stamp_ns: int, q: np.ndarray) -> None:
        """A ``/joint_states`` sample, kept ``history_s`` of sim time for the fallback. A stamp earlier than
        the newest one means the clock went back (a new run): the old history is forgotten."""
        if self._history and stamp_ns < self._history[-1][0]:
            self._history.clear()
        self._history.append((stamp_ns, q))
        while self._history and stamp_ns - self._history[0][0] > self.history_ns:
            self._history.popleft()

    def add_estimate(self, stamp_ns: int, item: Any, now: float) -> list[Answer]:
        """An estimate: answered now when its frame joint state is here, else it waits. One still waiting is
        superseded and answered first, with the fallback."""
        out: list[Answer] = []
        if self._pending is not None:
            old_ns, old, _ = self._pending
            self._pending = None
            out.append(self._fallback(old_ns, old))
        q = self._frames.get(stamp_ns)
        if q is not None:
            out.append(Answer(item, stamp_ns, q, "frame"))
        else:
            self._pending = (stamp_ns, item, now)
        return out

    def deadline(self) -> float | None:
        """The wall time at which :meth:`poll` answers the waiting estimate (None: none waits); the node arms
        one timer for it instead of polling."""
        return None if self._pending is None else self._pending[2] + self.wait

    def poll(self, now: float) -> list[Answer]:
        """The waiting estimate once it has waited ``wait`` seconds, answered with the fallback."""
        if self._pending is not None and now - self._pending[2] >= self.wait:
            stamp_ns, item, _ = self._pending
            self._pending = None
            return [self._fallback(stamp_ns, item)]
        return []

    def nearest(self, stamp_ns: int) -> np.ndarray | None:
        """The ``/joint_states`` q nearest to ``stamp_ns``, if within the tolerance."""
        if not self._history:
            return None
        stamps = np.array([s for s, _ in self._history])
        i = int(np.argmin(np.abs(stamps - stamp_ns)))
        if abs(stamps[i] - stamp_ns) <= self.tolerance_ns:
            return self._history[i][1]
        return None

    def _fallback(self, stamp_ns: int, item: Any) -> Answer:
        q = self.nearest(stamp_ns)
        return Answer(item, stamp_ns, q, "none" if q is None else "nearest")
