"""A node's health as ``/diagnostics`` reports it, pure Python (no rclpy): counters in, level + key/values out.

Every vs-suite node keeps cumulative counters (``Counters``): rejected inputs by kind (``BadInput``),
callbacks that raised (by exception type), frames it dropped, late commands, and a few of its own. About once
a second ``HealthMonitor.report`` turns them into one status (the node converts it to a
diagnostic_msgs/DiagnosticStatus in ``vs_interfaces.ros_main``):

* **ERROR** — a callback raised within the last ``window`` seconds (the node keeps running, but some message
  or timer did nothing): a bug, never an expected outcome.
* **WARN** — no new callback failure, but inputs were rejected within the window, or callbacks failed
  earlier (the count stays in the values).
* **OK** — otherwise.

The key/values always carry every cumulative counter (``callback_failures``, ``bad_inputs``,
``bad_input.<kind>``, ``callback_failure.<ExceptionType>``, ``dropped_frames``, ``late_commands``, and the
node's extras), so a recording shows when each started to grow.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Mapping
from dataclasses import dataclass, field
from enum import IntEnum

from .params import ParamSpec


class Level(IntEnum):
    """diagnostic_msgs/DiagnosticStatus levels."""

    OK = 0
    WARN = 1
    ERROR = 2


#: Parameters every node declares beside its own table (``ros_main.NodeHealth``).
HEALTH_SPECS = (
    ParamSpec(
        "fault_inject_raise",
        "",
        "FAULT INJECTION, for tests only: the subscription callback of this "
        "topic raises RuntimeError on every message (the node must count, log and report it on "
        "/diagnostics as ERROR, and keep running); empty = off",
    ),
)


@dataclass(frozen=True)
class Counters:
    """A snapshot of one node's cumulative counters."""

    bad_inputs: Mapping[str, int] = field(default_factory=dict)  #: rejected inputs by kind
    callback_failures: Mapping[str, int] = field(default_factory=dict)  #: by exception type
    dropped_frames: int = 0
    late_commands: int = 0
    extra: Mapping[str, int] = field(default_factory=dict)  #: the node's own counters (cumulative)

    @property
    def bad_total(self) -> int:
        return sum(self.bad_inputs.values())

    @property
    def failure_total(self) -> int:
        return sum(self.callback_failures.values())


@dataclass(frozen=True)
class Report:
    level: Level
    message: str
    values: tuple[tuple[str, str], ...]

    def value(self, key: str) -> str:
        return dict(self.values)[key]


def key_values(c: Counters) -> tuple[tuple[str, str], ...]:
    out = [
        ("callback_failures", c.failure_total),
        ("bad_inputs", c.bad_total),
        ("dropped_frames", c.dropped_frames),
        ("late_commands", c.late_commands),
    ]
    out += [(f"callback_failure.{k}", v) for k, v in sorted(c.callback_failures.items())]
    out += [(f"bad_input.{k}", v) for k, v in sorted(c.bad_inputs.items())]
    out += [(k, v) for k, v in sorted(c.extra.items())]
    return tuple((k, str(int(v))) for k, v in out)


def evaluate(now: Counters, before: Counters | None) -> tuple[Level, str]:
    """The level and message of ``now``, given the counters of ``window`` seconds ago (None: since start)."""
    failures = now.failure_total - (before.failure_total if before is not None else 0)
    bad = now.bad_total - (before.bad_total if before is not None else 0)
    if failures > 0:
        kinds = ", ".join(f"{k} x{v}" for k, v in sorted(now.callback_failures.items()))
        return Level.ERROR, f"{failures} callback failure(s) recently, {now.failure_total} in all ({kinds})"
    parts = []
    if now.failure_total:
        parts.append(f"{now.failure_total} callback failure(s) earlier")
    if bad > 0:
        new = {k: v - (before.bad_inputs.get(k, 0) if before is not None else 0) for k, v in now.bad_inputs.items()}
        parts.append(f"{bad} bad input(s) recently ({', '.join(f'{k} x{v}' for k, v in sorted(new.items()) if v)})")
    if parts:
        return Level.WARN, "; ".join(parts)
    return Level.OK, "ok"


class HealthMonitor:
    """Reports a node's counters; "recently" means within the last ``window`` seconds (of the ``now`` the
    caller passes: the node uses the wall clock, so a paused sim clock does not freeze its health)."""

    def __init__(self, window: float = 10.0):
        if not window > 0:
            raise ValueError(f"window must be > 0 s, got {window}")
        self.window = float(window)
        self._history: deque[tuple[float, Counters]] = deque()

    def report(self, now: float, counters: Counters) -> Report:
        self._history.append((now, counters))
        # keep the newest snapshot that is at least `window` old as the baseline
        while len(self._history) > 1 and now - self._history[1][0] >= self.window:
            self._history.popleft()
        t0, c0 = self._history[0]
        before = c0 if now - t0 >= self.window else None
        level, message = evaluate(counters, before)
        return Report(level, message, key_values(counters))
