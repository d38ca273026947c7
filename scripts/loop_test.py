#!/usr/bin/env python3
"""Run one graph test N times in a row and keep what each run measured (issue #17: figures from files, not logs).

Each run is ``pytest TEST`` with ``VS_RECORD_RESULTS=1`` and its own ``VS_RESULTS_DIR`` (so the figures a test
records with :func:`vs_testing.results.record_case` are this run's alone); the outcome, the wall time and every
recorded case go into one JSON under benchmarks/results/ (with provenance: commit, load before and during).
``scripts/reliability_doc.py`` renders it into docs/RELIABILITY.md.

    .venv/bin/python scripts/loop_test.py \\
        "tests/graph/test_reliability_faults.py::test_vs_run_respawned_recognition_reacquires_and_the_run_completes" \\
        --runs 10 --name respawn_loop
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))

from vs_interfaces.provenance import LoadSampler, read_result, write_result  # noqa: E402


def one_run(test: str, timeout: float) -> dict[str, Any]:
    with tempfile.TemporaryDirectory(prefix="vs_loop_") as tmp:
        env = {**os.environ, "VS_RECORD_RESULTS": "1", "VS_RESULTS_DIR": tmp}
        t0 = time.monotonic()
        try:
            r = subprocess.run(
                [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", test],
                cwd=REPO,
                env=env,
                capture_output=True,
                text=True,
                timeout=timeout,
            )
            rc, tail = r.returncode, (r.stdout + r.stderr).splitlines()[-15:]
        except subprocess.TimeoutExpired:
            rc, tail = -1, [f"timed out after {timeout:.0f} s"]
        cases: dict[str, Any] = {}
        for f in sorted(Path(tmp).glob("*.json")):
            cases.update(read_result(f)["figures"]["cases"])
        rec: dict[str, Any] = {"rc": rc, "ok": rc == 0, "wall_s": round(time.monotonic() - t0, 1), "cases": cases}
        if rc != 0:
            rec["log_tail"] = tail
        return rec


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("test", help="one pytest node id")
    ap.add_argument("--runs", type=int, default=10)
    ap.add_argument("--name", required=True, help="the result file: benchmarks/results/NAME.json")
    ap.add_argument("--timeout", type=float, default=900.0, help="wall seconds per run")
    a = ap.parse_args(argv)
    if a.runs < 1:
        ap.error("--runs must be >= 1")
    runs = []
    with LoadSampler() as load:
        for i in range(a.runs):
            rec = one_run(a.test, a.timeout)
            runs.append(rec)
            print(
                f"run {i + 1}/{a.runs}: {'pass' if rec['ok'] else 'FAIL'} in {rec['wall_s']} s "
                f"{json.dumps(rec['cases'])[:400]}",
                flush=True,
            )
    path = write_result(
        REPO / "benchmarks" / "results" / f"{a.name}.json",
        {"test": a.test, "runs": runs},
        load=load,
        command=["scripts/loop_test.py", *(argv if argv is not None else sys.argv[1:])],
    )
    print(f"{sum(r['ok'] for r in runs)}/{len(runs)} passed -> {path}")
    return 0 if all(r["ok"] for r in runs) else 1


if __name__ == "__main__":
    raise SystemExit(main())
