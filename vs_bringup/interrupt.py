"""Ctrl-C and SIGTERM for a process that spins rclpy: a request acted on at a safe point.

Python's default SIGINT handler raises KeyboardInterrupt wherever the main thread is when the signal lands. In an
rclpy spin loop that can be inside ``take_message``, while the message's Python object is being built; the
interrupt then comes out as pybind11's ``RuntimeError: Unable to convert call argument '0' to Python object``
instead, and vs-run exited 1 without its clean stop (a fresh-clone run at 6739c5e,
``test_ctrl_c_leaves_no_process_and_no_shm``; ``tests/graph/test_interrupt_in_rclpy.py`` reproduces the conversion
deterministically). :class:`StopRequest` only counts the signal while the graph runs; the loop calls
:meth:`StopRequest.check` between two ``spin_once`` and raises KeyboardInterrupt there, from plain Python.
vs-run, vs-topic and vs-bag use it (each after ``rclpy.init`` without rclpy's own signal handlers, which chain to
Python's default one).
"""

from __future__ import annotations

import signal
from types import FrameType


class StopRequest:
    """The signal handler of a process that spins rclpy (install it with :meth:`install`).

    While :attr:`armed` (the graph runs), the first SIGINT / SIGTERM is only counted, and :meth:`check` raises
    KeyboardInterrupt once at the next safe point. A second signal raises at once: the user insists, stop waiting
    for the graph's clean stop. Not armed (before the graph starts, after it stopped: no rclpy spin), every
    signal raises KeyboardInterrupt at once, as Python's default handler does.
    """

    def __init__(self) -> None:
        self.armed = False
        self.signals = 0
        self.acted = False

    def handler(self, signum: int, frame: FrameType | None) -> None:
        self.signals += 1
        if not self.armed or self.signals > 1:
            raise KeyboardInterrupt

    def check(self) -> None:
        """Raise KeyboardInterrupt once, at a safe point, for a signal counted while armed."""
        if self.signals and not self.acted:
            self.acted = True
            raise KeyboardInterrupt

    @property
    def requested(self) -> bool:
        return self.signals > 0

    def spin_once(self, node: object, timeout_sec: float) -> None:
        """``rclpy.spin_once`` between two :meth:`check`: a Ctrl-C ends the caller's loop here."""
        import rclpy

        self.check()
        rclpy.spin_once(node, timeout_sec=timeout_sec)
        self.check()

    def install(self) -> None:
        """SIGINT and SIGTERM to :meth:`handler`, also when the process was started with SIGINT ignored (a
        background job of a non-interactive shell, which Python would otherwise keep)."""
        signal.signal(signal.SIGINT, self.handler)
        signal.signal(signal.SIGTERM, self.handler)
