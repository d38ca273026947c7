"""Frame bookkeeping of the recogniser node, pure Python (no rclpy): stereo pairing by exact stamp, the
buffer of frame-stamped joint states for MFF, and the newest-wins hand-off from the subscription
callbacks to the worker that runs the GA.

Stamps are integer nanoseconds (``conversions.stamp_to_ns``); nodes never compute other nodes' stamps,
they compare them.
"""

from __future__ import annotations

import threading
from dataclasses import dataclass, field
from typing import Any

import numpy as np

SIDES = ("left", "right")


@dataclass(frozen=True)
class Reject:
    kind: str  #: a short key for ``BadInput`` (one throttled log line per kind)
    detail: str


@dataclass(frozen=True)
class Pair:
    stamp_ns: int
    left: Any
    right: Any


class StereoPairer:
    """Pairs left and right images with exactly the same stamp.

    * An image older than the last pair is rejected (``out_of_order``). One stamped exactly like the last
      pair may pair again: a publisher that re-sends a frame (vs_sim re-publishes frame 0 until it is
      answered) gets it answered; the consumer decides what a repeat means.
    * A second image of the same side and stamp while the first still waits is rejected (``duplicate``).
    * When a pair is made at stamp t, every image still waiting with a stamp < t will never be paired:
      it is dropped (``unpaired``). At most ``max_pending`` images wait per side (the oldest goes).
    """

    def __init__(self, max_pending: int = 8):
        if max_pending < 1:
            raise ValueError(f"max_pending must be >= 1, got {max_pending}")
        self.max_pending = max_pending
        self.pending: dict[str, dict[int, Any]] = {s: {} for s in SIDES}
        self.last_pair_ns: int | None = None

    def add(self, side: str, stamp_ns: int, item: Any) -> tuple[Pair | None, list[Reject]]:
        if side not in SIDES:
            raise ValueError(f"side must be 'left' or 'right', got {side!r}")
        rejects: list[Reject] = []
        if self.last_pair_ns is not None and stamp_ns < self.last_pair_ns:
            return None, [
                Reject(
                    "out_of_order",
                    f"{side} image stamped {stamp_ns} ns is older than the "
                    f"last stereo pair ({self.last_pair_ns} ns); dropped",
                )
            ]
        mine = self.pending[side]
        if stamp_ns in mine:
            return None, [Reject("duplicate", f"a second {side} image stamped {stamp_ns} ns; dropped")]
        mine[stamp_ns] = item
        while len(mine) > self.max_pending:
            old = min(mine)
            del mine[old]
            rejects.append(
                Reject(
                    "unpaired",
                    f"{side} image stamped {old} ns found no partner among {self.max_pending} waiting images; dropped",
                )
            )
        other = self.pending["right" if side == "left" else "left"]
        if stamp_ns not in other:
            return None, rejects
        pair = Pair(
            stamp_ns,
            mine.pop(stamp_ns) if side == "left" else other.pop(stamp_ns),
            other.pop(stamp_ns) if side == "left" else mine.pop(stamp_ns),
        )
        for s in SIDES:
            for old in [t for t in self.pending[s] if t < stamp_ns]:
                del self.pending[s][old]
                rejects.append(
                    Reject(
                        "unpaired",
                        f"{s} image stamped {old} ns has no partner and is older "
                        f"than the pair at {stamp_ns} ns; dropped",
                    )
                )
        self.last_pair_ns = stamp_ns
        return pair, rejects


@dataclass(frozen=True)
class JointSample:
    stamp_ns: int
    q: np.ndarray
    q_dot: np.ndarray


class JointStateBuffer:
    """The last ``capacity`` frame-stamped joint states, looked up by exact stamp (thread-safe).

    A joint state that arrived but was rejected is remembered by its stamp (``reject``): a look-up of that stamp
    returns None at once instead of waiting for a sample that will not come."""

    def __init__(self, capacity: int = 64):
        self.capacity = capacity
        self._items: dict[int, JointSample] = {}
        self._rejected: dict[int, None] = {}  # insertion-ordered set of the stamps of rejected joint states
        self._cond = threading.Condition()

    def add(self, stamp_ns: int, q: np.ndarray, q_dot: np.ndarray) -> None:
        with self._cond:
            self._items[stamp_ns] = JointSample(stamp_ns, np.asarray(q, float), np.asarray(q_dot, float))
            while len(self._items) > self.capacity:
                del self._items[min(self._items)]
            self._cond.notify_all()

    def reject(self, stamp_ns: int) -> None:
        """A joint state stamped ``stamp_ns`` arrived and was refused: nothing is to be waited for at that stamp."""
        with self._cond:
            self._rejected[stamp_ns] = None
            while len(self._rejected) > self.capacity:
                del self._rejected[next(iter(self._rejected))]
            self._cond.notify_all()

    def newest_ns(self) -> int | None:
        with self._cond:
            return max(self._items) if self._items else None

    def at(self, stamp_ns: int, wait: float = 0.0) -> JointSample | None:
        """The sample stamped exactly ``stamp_ns``, waiting up to ``wait`` seconds (wall) for it (no wait for a
        stamp whose joint state was rejected)."""
        with self._cond:
            self._cond.wait_for(lambda: stamp_ns in self._items or stamp_ns in self._rejected, timeout=max(0.0, wait))
            return self._items.get(stamp_ns)


@dataclass
class LatestSlot:
    """Newest-wins hand-off of work items between threads: ``put`` replaces an item the consumer has not
    taken yet (and counts it as dropped), so a slow consumer never builds a backlog."""

    dropped: int = 0
    _item: Any = None
    _has: bool = False
    _closed: bool = False
    _cond: threading.Condition = field(default_factory=threading.Condition)

    def put(self, item: Any) -> bool:
        """Store ``item``; True when it replaced (dropped) one that was still waiting."""
        with self._cond:
            replaced = self._has
            if replaced:
                self.dropped += 1
            self._item, self._has = item, True
            self._cond.notify_all()
            return replaced

    def take(self, timeout: float | None = None) -> tuple[Any, int] | None:
        """(item, number of items dropped since the last take), or None after ``timeout`` / ``close``."""
        with self._cond:
            self._cond.wait_for(lambda: self._has or self._closed, timeout=timeout)
            if not self._has:
                return None
            item, dropped = self._item, self.dropped
            self._item, self._has, self.dropped = None, False, 0
            return item, dropped

    def close(self) -> None:
        with self._cond:
            self._closed = True
            self._cond.notify_all()
