"""Run a command that dies with the process that started it (Linux ``prctl(PR_SET_PDEATHSIG)``).

    python -m vs_bringup.pdeathsig PARENT_PID COMMAND [ARGS...]

sets the parent-death signal of this process to SIGTERM, checks that its parent is still ``PARENT_PID`` (the
parent may have died before the prctl: then it exits at once) and ``exec``s COMMAND, which keeps the setting (a
parent-death signal survives ``execve``). ``ProcessGraph.start_node`` starts every node through it, so a node
started by vs-run or by the test harness gets SIGTERM (a clean shutdown) when its parent dies, even by SIGKILL:
a killed pytest or vs-run leaves no orphan ``vs-*`` process talking to later runs. A wrapper process instead of
``Popen(preexec_fn=...)``: a callback between fork and exec is unsafe in a process with threads (rclpy's).

Caveat of the kernel: the signal comes when the *thread* that forked the child exits; vs-run and the harness
start nodes from their main thread. Elsewhere than Linux the command is simply exec'd.
"""

from __future__ import annotations

import ctypes
import os
import signal
import sys

PR_SET_PDEATHSIG = 1


def set_parent_death_signal(sig: int = signal.SIGTERM) -> bool:
    """prctl(PR_SET_PDEATHSIG, sig) for this process; False where unavailable (not Linux)."""
    if not sys.platform.startswith("linux"):
        return False
    libc = ctypes.CDLL(None, use_errno=True)
    if libc.prctl(PR_SET_PDEATHSIG, int(sig), 0, 0, 0) != 0:
        raise OSError(ctypes.get_errno(), "prctl(PR_SET_PDEATHSIG) failed")
    return True


def wrap(cmd: list[str], parent_pid: int | None = None) -> list[str]:
    """``cmd`` run through this module, dying with ``parent_pid`` (default: the calling process)."""
    return [sys.executable, "-m", "vs_bringup.pdeathsig", str(parent_pid or os.getpid()), *cmd]


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    if len(args) < 2:
        print("usage: python -m vs_bringup.pdeathsig PARENT_PID COMMAND [ARGS...]", file=sys.stderr)
        return 2
    parent, cmd = int(args[0]), args[1:]
    set_parent_death_signal()
    if os.getppid() != parent:  # the parent died before the prctl took effect
        return 1
    os.execvp(cmd[0], cmd)
    return 127  # not reached


if __name__ == "__main__":
    raise SystemExit(main())
