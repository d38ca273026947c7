#!/usr/bin/env python3
"""Run E1 across two network namespaces (scripts/netns_e1.sh) for each network condition and write one JSON
with provenance: benchmarks/results/netns_e1.json (read by scripts/reliability_doc.py for docs/RELIABILITY.md).

    sudo .venv/bin/python scripts/netns_sweep.py [--duration 20] [--cases onehost,onehost_shm,base,loss1,...]

Cases: ``onehost`` (all four nodes on host A: the same namespaces, discovery and UDP-only transport, the link
not crossed; the baseline each network row is read against), ``onehost_shm`` (the same with the suite's default
shared-memory profile: what the UDP transport itself costs), ``base`` (two hosts, no shaping), ``lossN`` (N % of
the packets leaving each end dropped, nftables), ``rateK`` (tc tbf, K kbit/s each way), ``delayD`` (tc netem, D ms;
this kernel has no sch_netem: the case records that), ``base_loadN`` (two hosts while N other processes spin on
the CPU: what a loaded machine does to the same run). Each case: settling time, final error, missed commands (the
sim's count), servo states.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))

from vs_interfaces.provenance import LoadSampler, provenance, write_result  # noqa: E402


def busy(n: int) -> list[subprocess.Popen]:
    """``n`` processes that spin on the CPU (the load a ``base_loadN`` case runs under)."""
    return [subprocess.Popen([sys.executable, "-c", "while True: pass"]) for _ in range(n)]


def args_for(case: str) -> list[str]:
    if case == "base":
        return []
    if case == "onehost":
        return ["--one-host"]
    if case == "onehost_shm":
        return ["--one-host", "--transport", "shm"]
    if case.startswith("base_load"):
        return []
    for prefix, opt in (("loss", "--loss"), ("rate", "--rate"), ("delay", "--delay")):
        if case.startswith(prefix):
            return [opt, case[len(prefix) :]]
    raise SystemExit(f"unknown case {case!r}")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--duration", type=float, default=20.0)
    ap.add_argument("--cases", default="onehost,onehost_shm,base,loss1,loss5,rate5000,delay20")
    ap.add_argument("--out", type=Path, default=REPO / "benchmarks" / "results" / "netns_e1.json")
    ap.add_argument("--workdir", type=Path, default=Path("/tmp/vs_netns_sweep"))
    a = ap.parse_args()
    started = provenance(REPO)
    results = {}
    with LoadSampler() as load:
        for case in a.cases.split(","):
            out = a.workdir / case
            cmd = [
                str(REPO / "scripts" / "netns_e1.sh"),
                "--duration",
                str(a.duration),
                "--out",
                str(out),
                *args_for(case),
            ]
            print(f"[sweep] {case}: {' '.join(cmd)}", flush=True)
            spinners = busy(int(case[len("base_load") :])) if case.startswith("base_load") else []
            try:
                r = subprocess.run(cmd, capture_output=True, text=True, timeout=3600)
            finally:
                for sp in spinners:
                    sp.kill()
                    sp.wait()
            line = next((x for x in r.stdout.splitlines() if x.startswith("NETNS_RESULT ")), None)
            res = json.loads(line.split(" ", 1)[1]) if line else {}
            res.update(
                case=case, exit_code=r.returncode, command=" ".join(cmd[0:1] + cmd[3:]).replace(str(REPO) + "/", "")
            )
            if r.returncode == 3 or not line:
                res["stderr_tail"] = r.stderr.strip().splitlines()[-3:]
            results[case] = res
            print(
                f"[sweep] {case}: exit {r.returncode}, missed {res.get('missed_commands')} of "
                f"{res.get('frames')} frames, settling {res.get('settling', {}).get('position_s')} s",
                flush=True,
            )
    write_result(
        a.out,
        {
            "duration_s": a.duration,
            "started": {k: started[k] for k in ("git_commit", "git_dirty", "date")},
            "cases": results,
        },
        load=load,
        command=sys.argv,
    )
    print(f"[sweep] wrote {a.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
