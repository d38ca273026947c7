"""What a recorder's subscription lost, from the DDS sequence numbers of the samples it received (no rclpy).

DDS numbers each writer's samples 1, 2, 3 ... and a reader sees the number of every sample it takes, but not
which writer sent it. Per topic, ``SequenceLossCounter`` counts the numbers that never arrived: those before
the first one received (published before the reader matched the writer) and the gaps between (a queue that
overflowed, a best-effort sample lost).

A number that does not follow the last one (``seq <= last``) is either a **new writer** (a respawned node
numbers from 1 again) or **another writer** of a topic several publish at once (``/diagnostics``: every node).
The reader's cumulative matched count (``matched_total``, from DDS matched events) tells them apart: a new
writer was matched since the numbering last started, another live writer was not. The dead writer of a
respawned node stays matched until its lease ends, so the current matched count cannot tell; an earlier
version gave up on every topic with two matched writers and so never counted a respawned node's losses.
A topic found to have several live writers is ``multi`` and not counted (its numbers interleave).
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass
class SequenceLossCounter:
    """Losses of one topic's samples. Feed every received sample's ``seq`` with the reader's ``matched_total``
    at that moment."""

    before_first: int = 0  #: numbers below a writer's first received sample
    gaps: int = 0  #: numbers skipped between received samples of one writer
    writers_seen: int = 0  #: writers whose numbering was followed (1 + respawns)
    multi: bool = False  #: several live writers interleave: nothing can be counted
    _last: int | None = None
    _total_at_start: int = 0

    def sample(self, seq: object, matched_total: int) -> None:
        if not isinstance(seq, int) or seq <= 0 or seq >= 2**63 or self.multi:  # not provided by the RMW
            return
        if self._last is None or seq <= self._last:
            if self._last is not None and matched_total <= self._total_at_start:
                self.multi = True  # numbering restarted without a newly matched writer: another live one
                return
            self.writers_seen += 1
            self.before_first += seq - 1
            self._total_at_start = matched_total
        elif seq > self._last + 1:
            self.gaps += seq - self._last - 1
        self._last = seq

    @property
    def lost(self) -> int:
        return 0 if self.multi else self.before_first + self.gaps
