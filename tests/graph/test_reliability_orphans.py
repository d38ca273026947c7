"""No orphans (issue #17): a node started by ``ProcessGraph`` (vs-run's and the test harness's) dies with the
process that started it, even when that one is SIGKILLed (``vs_bringup.pdeathsig``: PR_SET_PDEATHSIG = SIGTERM,
then the node's clean shutdown). Before, a killed pytest or vs-run left its vs-* nodes running, talking to later
runs on a freed domain."""

from __future__ import annotations

import signal
import subprocess
import sys
import textwrap
import time

import psutil
import pytest

pytestmark = pytest.mark.graph

PARENT = textwrap.dedent(
    """
    import sys, time
    from vs_bringup.graph import ProcessGraph
    g = ProcessGraph()
    node = g.start_node("vs-servo", name="servo")
    print(node.proc.pid, flush=True)
    time.sleep(600)
    """
)


def test_a_node_dies_with_its_killed_parent():
    parent = subprocess.Popen([sys.executable, "-c", PARENT], stdout=subprocess.PIPE, text=True)
    try:
        child_pid = int(parent.stdout.readline())
        child = psutil.Process(child_pid)
        # the node runs (the wrapper exec'd it: the same pid, the node's own command line)
        end = time.monotonic() + 60
        while "vs-servo" not in " ".join(child.cmdline()) and time.monotonic() < end:
            time.sleep(0.1)
        assert "vs-servo" in " ".join(child.cmdline()) and child.is_running()
        time.sleep(2.0)  # let it get into its spin loop
        parent.send_signal(signal.SIGKILL)
        t_kill = time.monotonic()
        parent.wait(timeout=10)
        try:
            child.wait(timeout=30)  # SIGTERM from the kernel -> a clean shutdown
        except psutil.TimeoutExpired:
            child.kill()
            raise AssertionError("the node outlived its SIGKILLed parent by 30 s: an orphan") from None
        print(f"the node exited {time.monotonic() - t_kill:.2f} s after its parent was SIGKILLed")
    finally:
        if parent.poll() is None:
            parent.kill()
