"""Fixtures shared by graph test modules (vs_run_cli.py is imported by name: pytest puts tests/graph on sys.path)."""

from __future__ import annotations

import subprocess
from pathlib import Path

import pytest
from vs_run_cli import E1_SHORT, vs_run


@pytest.fixture(scope="session")
def e1_short_run(tmp_path_factory) -> tuple[Path, subprocess.CompletedProcess[str]]:
    """``E1_SHORT`` run once for the session (its folder, vs-run's result): for the tests that only read what the
    run wrote (test_run_graph.py, test_foxglove_recording.py); a test that needs a run of its own starts it."""
    out = tmp_path_factory.mktemp("e1_short") / "e1"
    return out, vs_run([*E1_SHORT, "--out", str(out)])
