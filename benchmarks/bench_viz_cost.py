"""What TF and markers cost: lockstep real-time factor of a short E1 with them off (A) and on (B), A B A B.

Each run is `vs-run e1_step --set duration=D` (A adds tf:=false on vs-sim and vs-recognition and markers:=false);
the real-time factor is the analysis' `timing.real_time_factor` (sim time over wall time between the first and
the last /clock of the recording). Pairs are compared run by run (B/A), so a change of the machine's load between
pairs does not bias the ratio as much as one long A then one long B would.

    .venv/bin/python benchmarks/bench_viz_cost.py [--pairs 2] [--duration 5]
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path

from vs_interfaces.provenance import LoadSampler, write_result

OFF = [
    "--set",
    "nodes.sim.params.tf=false",
    "--set",
    "nodes.recognition.params.tf=false",
    "--set",
    "nodes.recognition.params.markers=false",
]


def rtf(args: list[str], duration: float) -> float:
    with tempfile.TemporaryDirectory() as d:
        out = Path(d) / "run"
        r = subprocess.run(
            [
                str(Path(sys.executable).parent / "vs-run"),
                "e1_step",
                "--quiet",
                "--set",
                f"duration={duration}",
                "--out",
                str(out),
                *args,
            ],
            capture_output=True,
            text=True,
        )
        if r.returncode != 0:
            raise SystemExit(f"vs-run failed: {r.stderr[-2000:]}")
        fig = json.loads((out / "analysis" / "run_figures.json").read_text())
        return float(fig["timing"]["real_time_factor"])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--pairs", type=int, default=2)
    ap.add_argument("--duration", type=float, default=5.0)
    ap.add_argument("--out", default=str(Path(__file__).parent / "results" / "bench_viz_cost.json"))
    a = ap.parse_args()
    pairs = []
    with LoadSampler() as load:
        for _ in range(a.pairs):
            off = rtf(OFF, a.duration)
            on = rtf([], a.duration)
            pairs.append({"rtf_off": off, "rtf_on": on, "ratio_on_off": round(on / off, 4)})
            print(pairs[-1], flush=True)
    ratios = [p["ratio_on_off"] for p in pairs]
    figures = {
        "what": "lockstep RTF of E1 with TF + markers on vs off (A B A B)",
        "duration_s": a.duration,
        "pairs": pairs,
        "ratio_min": min(ratios),
        "ratio_max": max(ratios),
        "drop_percent_worst": round(100 * (1 - min(ratios)), 2),
    }
    write_result(a.out, figures, load=load, command=sys.argv)
    print(json.dumps(figures, indent=1))


if __name__ == "__main__":
    main()
