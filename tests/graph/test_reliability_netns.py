"""E1 across two network namespaces joined by a veth pair (issue #9, part 4): scripts/netns_e1.sh.

vs-sim on one "host", vs-recognition + vs-servo + vs-record on the other, UDP only, discovery limited to
the link. The run must complete and the hand must settle (the analysis of the recorded MCAP). Needs root
(network namespaces); skipped otherwise. The 20 ms / 5 % netem run is the documented command in
docs/RELIABILITY.md (it takes minutes), not a test.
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
    r = subprocess.run([str(SCRIPT), "--duration", "10", "--out", str(tmp_path / "netns")], capture_output=True,
                       text=True, timeout=900)
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
    line = next(l for l in r.stdout.splitlines() if l.startswith("NETNS_RESULT "))
    res = json.loads(line.split(" ", 1)[1])
    print(line)
    st = res["settling"]
    assert st["position_s"] is not None and st["orientation_s"] is not None, res
    fin = res["final"]
    assert max(abs(fin[k]) for k in ("x", "y", "z")) < 5.0, res  # mm
    assert res["servo_states"]["TRACKING"] + res["servo_states"]["LIMIT"] > 0.5, res
    # nothing shared but the link: no namespace is left behind
    left = subprocess.run(["ip", "netns", "list"], capture_output=True, text=True).stdout
    import re

    assert not [l for l in left.splitlines() if re.match(r"vs\d+[ab]\b", l)], left
