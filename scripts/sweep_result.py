#!/usr/bin/env python3
"""A sweep's table as a results file a document can quote: per condition, each report figure over the seeds.

    .venv/bin/python scripts/sweep_result.py runs/sweeps/paper_kv benchmarks/results/paper_kv.json

Reads SWEEP_DIR/sweep.json (``vs-run sweep``) and writes OUT with the provenance of this checkout (refused when
the sweep's runs are from another commit): the sweep's file, command, commit, hosts and load, and per condition
its axes, seeds and each report figure's n, mean, std and 95 % confidence interval (``vs_analysis.statistics``).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from vs_analysis.statistics import stat
from vs_bringup.sweep import figure
from vs_interfaces.provenance import git_commit, write_result


def summarise(doc: dict) -> dict:
    report = doc["sweep"]["report"]
    by: dict[str, list[dict]] = {}
    for r in doc["runs"]:
        by.setdefault(r["condition"], []).append(r)
    conditions = {}
    for cond, runs in by.items():
        ok = [r for r in runs if not r.get("failure")]
        conditions[cond] = {
            "axes": runs[0]["axes"],
            "seeds": sorted(r["seed"] for r in ok),
            "failed": sorted(r["name"] for r in runs if r.get("failure")),
            "figures": {k: stat([figure(r, k) for r in ok], 5) for k in report},
        }
    return {
        "sweep": doc["sweep"],
        "command": doc["command"],
        "sweep_commit": doc["expected_commit"],
        "sweep_date": doc["date"],
        "sweep_load": doc["provenance"].get("load"),
        "hosts": doc["hosts"],
        "conditions": conditions,
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("sweep_dir", type=Path)
    ap.add_argument("out", type=Path)
    a = ap.parse_args(argv)
    doc = json.loads((a.sweep_dir / "sweep.json").read_text())
    here = git_commit()
    if doc["expected_commit"] != here:
        print(f"{a.sweep_dir}: its runs are from {doc['expected_commit'][:10]}, this checkout is {here[:10]}",
              file=sys.stderr)  # fmt: skip
        return 1
    write_result(a.out, summarise(doc), command=["scripts/sweep_result.py", *(argv or sys.argv[1:])])
    print(f"wrote {a.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
