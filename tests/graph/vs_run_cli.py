"""vs-run as the graph tests call it (imported by name: pytest puts tests/graph on sys.path)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path
from typing import Any

from vs_bringup import pdeathsig

VS_RUN = str(Path(sys.executable).parent / "vs-run")
#: A short E1 in lockstep with MFF (a lockstep_timeout far beyond any answer time: on a loaded machine an answer
#: slower than the default 1 s wall would make the sim proceed with q̇_d = 0, a missed command); run once per
#: session by the e1_short_run fixture (tests/graph/conftest.py).
E1_SHORT = ["e1_step", "--mff", "on", "--set", "duration=3.0", "--set", "nodes.sim.params.lockstep_timeout=60"]


def vs_run(args: list[str], timeout: float = 400, **kw: Any) -> subprocess.CompletedProcess[str]:
    """Run ``vs-run ARGS`` to the end (output captured as text; ``kw`` go to ``subprocess.run``)."""
    # through the pdeathsig wrapper (it execs vs-run): a killed pytest takes vs-run and its nodes along
    return subprocess.run(pdeathsig.wrap([VS_RUN, *args]), capture_output=True, text=True, timeout=timeout, **kw)
