"""E1 across two network namespaces joined by a veth pair (issue #9, part 4): scripts/netns_e1.sh.

vs-sim on one "host", vs-recognition + vs-servo + vs-record on the other, UDP only, discovery limited to
the link. The run must complete with every frame answered (0 missed commands: issue #17, the UDP profile's socket
buffers and heartbeats) and the hand must converge (the analysis of the recorded MCAP). Needs root
(network namespaces); skipped otherwise. The loss / rate-limit runs are
scripts/netns_sweep.py (minutes each), not tests.
"""

from __future__ import annotations

import json
import os
import subprocess
from pathlib import Path

import pytest

pytestmark = [pytest.mark.graph, pytest.mark.slow, pytest.mark.long]

SCRIPT = Path(__file__).resolve().parents[2] / "scripts" / "netns_e1.sh"


@pytest.mark.skipif(os.geteuid() != 0, reason="network namespaces need root")
def test_e1_converges_across_two_network_namespaces(tmp_path):
    r = subprocess.run(
        [str(SCRIPT), "--duration", "10", "--out", str(tmp_path / "netns")], capture_output=True, text=True, timeout=900
    )
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
    line = next(l for l in r.stdout.splitlines() if l.startswith("NETNS_RESULT "))
    res = json.loads(line.split(" ", 1)[1])
    print(line)
    # the network's part: every frame answered (the sim counts no missed command), the recording complete
    assert res["missed_commands"] == 0 and res["frames"] == 300, res
    rec = res["recording"]
    assert rec["lost_total"] == 0 and rec["frames_without_command"] == 0 and rec["frames_without_estimate"] == 0, rec
    # and the arm converges as in a one-host run (orientation settles, position within 10 mm at 10 s)
    assert res["settling"]["orientation_s"] is not None, res
    fin = res["final"]
    assert max(abs(fin[k]) for k in ("x", "y", "z")) < 10.0, res  # mm
    assert res["servo_states"]["TRACKING"] + res["servo_states"]["LIMIT"] > 0.5, res
    # nothing shared but the link: no namespace is left behind
    left = subprocess.run(["ip", "netns", "list"], capture_output=True, text=True).stdout
    import re

    assert not [l for l in left.splitlines() if re.match(r"vs\d+[ab]\b", l)], left
