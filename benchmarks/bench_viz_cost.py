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

from vs_interfaces.provenance import LoadSampler, provenance_line, read_result, replace_block, write_result

REPO = Path(__file__).resolve().parent.parent
DOC = REPO / "docs" / "performance.md"
BLOCK = "bench_viz_cost"  # <!-- bench_viz_cost:begin --> ... :end -->


def docs_block(path: Path) -> str:
    """docs/performance.md's sentence on the cost of TF and markers, from the JSON ``path`` (never typed by hand)."""
    doc = read_result(path)
    f = doc["figures"]
    ratios = ", ".join(f"{p['ratio_on_off']:.3f}" for p in f["pairs"])
    load = doc["provenance"].get("load", {})
    if not load.get("quiet"):
        verdict = "not decisive either way (the machine was not quiet: re-run it on a quiet one)"
    elif f["ratio_min"] >= 0.9:
        verdict = "a drop within the 10 % bound"
    else:
        verdict = f"a drop of up to {f['drop_percent_worst']:.1f} %, beyond the 10 % bound"
    return (
        f"Cost of TF and markers, measured (`benchmarks/bench_viz_cost.py --pairs {len(f['pairs'])} "
        f"--duration {f['duration_s']:g}`, lockstep E1, A = `tf:=false` + `markers:=false`, B = defaults, A B A B): "
        f"on/off RTF ratio per pair {ratios}, {verdict} (`{path.relative_to(REPO)}`; "
        f"{provenance_line(doc)})."
    )


def write_docs(path: Path) -> None:
    replace_block(DOC, BLOCK, docs_block(path))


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
    ap.add_argument("--docs-only", action="store_true", help="only rewrite docs/performance.md's sentence from --out")
    a = ap.parse_args()
    if a.docs_only:
        write_docs(Path(a.out).resolve())
        return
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
