"""docs/RELIABILITY.md and the README's reliability counts are what scripts/reliability_doc.py generates, and every
row of the bad-input table (the case tables of tests/graph/test_reliability_bad_input.py) has ten kinds or more."""

from __future__ import annotations

import importlib.util
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]


def _script(name: str):
    spec = importlib.util.spec_from_file_location(name, REPO / "scripts" / f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.mark.process
def test_generated_blocks_are_up_to_date():
    r = subprocess.run([sys.executable, "scripts/reliability_doc.py", "--check"], cwd=REPO, capture_output=True)
    assert r.returncode == 0, (r.stdout + r.stderr).decode() + " (run .venv/bin/python scripts/reliability_doc.py)"


def test_every_bad_input_row_has_ten_kinds():
    rows = _script("reliability_doc").bad_input_rows()
    short = [(node, topic, k) for node, topic, k, _n in rows if k < 10]
    assert not short, short
