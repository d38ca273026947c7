"""Figures a graph test measured, for the docs: with ``VS_RECORD_RESULTS=1`` a test writes its case's figures into
a JSON under benchmarks/results/ (with provenance, one file per test module, one entry per case) that
scripts/reliability_doc.py renders; without it (``make test``) nothing is written and the tree stays clean."""

from __future__ import annotations

import os
import sys
from pathlib import Path
from typing import Any

RESULTS = Path(__file__).resolve().parent.parent / "benchmarks" / "results"


def results_dir() -> Path:
    """Where ``record_case`` writes: benchmarks/results/, or ``VS_RESULTS_DIR`` (scripts/loop_test.py gives each
    run of a loop its own directory)."""
    return Path(os.environ.get("VS_RESULTS_DIR") or RESULTS)


def recording() -> bool:
    return bool(os.environ.get("VS_RECORD_RESULTS"))


def record_case(name: str, case: str, figures: dict[str, Any]) -> Path | None:
    """Merge ``figures`` as ``cases[case]`` into benchmarks/results/``name``.json (only when recording)."""
    if not recording():
        return None
    from vs_interfaces.provenance import read_result, write_result

    path = results_dir() / f"{name}.json"
    cases = read_result(path)["figures"]["cases"] if path.exists() else {}
    cases[case] = figures
    return write_result(path, {"cases": cases}, command=["VS_RECORD_RESULTS=1", "pytest", *sys.argv[1:]])
