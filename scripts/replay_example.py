#!/usr/bin/env python3
"""The README's `vs-replay` example, run for real: a short E1 recorded by vs-run, then replayed twice into a fresh
vs-recognition, with the recorded settings and with population 50; what vs-replay printed goes into
benchmarks/results/replay_example.json and README.md's <!-- replay_example:begin/end --> block.

    .venv/bin/python scripts/replay_example.py             # ~1 min (lockstep: the output does not depend on load)
    .venv/bin/python scripts/replay_example.py --docs-only
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
from pathlib import Path

from vs_interfaces.provenance import provenance_line, read_result, replace_block, write_result

REPO = Path(__file__).resolve().parent.parent
OUT = REPO / "benchmarks" / "results" / "replay_example.json"
README = REPO / "README.md"
BIN = Path(sys.executable).parent
DURATION = 10.0
OTHER = "nodes.recognition.params.population=50"


def _run(cmd: list[str]) -> str:
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=900)
    if r.returncode != 0:
        raise SystemExit(f"{cmd} failed ({r.returncode}): {r.stderr[-2000:]}")
    return r.stdout


def _table(stdout: str) -> list[str]:
    """vs-replay's closing table and its comparison line, without the prefix."""
    lines = [ln.removeprefix("[vs-replay] ") for ln in stdout.splitlines() if ln.startswith("[vs-replay] ")]
    start = next(i for i, ln in enumerate(lines) if "original" in ln and "replay" in ln)
    return [ln for ln in lines[start:] if not ln.startswith("figures:")]


def measure(work: Path) -> dict:
    run = work / "e1"
    _run([str(BIN / "vs-run"), "e1_step", "--mff", "on", "--quiet", "--out", str(run), "--set", f"duration={DURATION}"])
    same = _table(_run([str(BIN / "vs-replay"), str(run / "run.mcap"), "--out", str(work / "same")]))
    other = _table(_run([str(BIN / "vs-replay"), str(run / "run.mcap"), "--out", str(work / "p50"), "--set", OTHER]))
    return {"duration_s": DURATION, "same_settings": same, "population_50": other}


def docs_block(doc: dict) -> str:
    f = doc["figures"]
    return "\n".join(
        [
            "```",
            f"$ .venv/bin/vs-replay runs/e1/run.mcap --out runs/e1/p50 --set {OTHER}",
            *f["population_50"],
            "```",
            "",
            f"With the recorded settings instead: `{f['same_settings'][-1]}` (E1 with MFF, {f['duration_s']:g} s, "
            f"`scripts/replay_example.py` -> `benchmarks/results/replay_example.json`; {provenance_line(doc)}).",
        ]
    )


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", type=Path, default=OUT)
    ap.add_argument("--docs-only", action="store_true")
    args = ap.parse_args(argv)
    if not args.docs_only:
        with tempfile.TemporaryDirectory(prefix="vs_replay_example_") as tmp:
            write_result(args.out, measure(Path(tmp)), command=sys.argv)
    doc = read_result(args.out)
    replace_block(README, "replay_example", docs_block(doc))
    print(docs_block(doc))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
