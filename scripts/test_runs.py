#!/usr/bin/env python3
"""Record one ``make test`` run on a fresh clone (issue #17: "10 + 3 make test runs", docs/RELIABILITY.md §6).

Clones ``--ref`` (default ``main``) of ``--source`` (default: this repository) into a temporary directory, runs
``make setup`` there (timed on its own), then ``make test`` with ``--junitxml`` and appends one record to
``docs/reliability_runs.json`` (this repository's, with :mod:`vs_interfaces.provenance`): the clone's commit, the
date, passed / failed / errors / skipped counts, the failed test ids, the durations, the load average before and
during the run and the CPU hog beside it.

    .venv/bin/python scripts/test_runs.py                 # one plain run
    .venv/bin/python scripts/test_runs.py --hog 2         # with 2 busy-loop processes beside it
    .venv/bin/python scripts/test_runs.py --pytest-args "tests/unit/test_paper_constants.py -q"   # a smoke run

``--hog N`` starts N ``python -c 'while True: pass'`` processes (stress-ng is not installed here) and ends them,
by their pids, when the run is over. Then ``scripts/reliability_doc.py`` renders the records (and the number of
consecutive passing runs per commit) into docs/RELIABILITY.md. One record per call: run it again for a series.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import shlex
import subprocess
import sys
import tempfile
import time
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Any

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))

from vs_interfaces.provenance import LoadSampler, provenance, read_result, write_result  # noqa: E402

RUNS = REPO / "docs" / "reliability_runs.json"


def junit_counts(path: Path) -> dict[str, Any]:
    """passed / failed / errors / skipped and the failed (or errored) test ids of a pytest ``--junitxml`` file."""
    counts = {"passed": 0, "failed": 0, "errors": 0, "skipped": 0}
    failed: list[str] = []
    for case in ET.parse(path).getroot().iter("testcase"):
        tid = f"{case.get('classname', '')}::{case.get('name', '')}"
        kinds = {child.tag for child in case}
        if "failure" in kinds:
            counts["failed"] += 1
            failed.append(tid)
        elif "error" in kinds:
            counts["errors"] += 1
            failed.append(tid)
        elif "skipped" in kinds:
            counts["skipped"] += 1
        else:
            counts["passed"] += 1
    return {**counts, "failed_ids": failed}


class Hog:
    """``n`` busy-loop processes beside the run, ended by their own pids."""

    def __init__(self, n: int):
        self.n = n
        self.procs: list[subprocess.Popen[bytes]] = []

    def __enter__(self) -> Hog:
        for _ in range(self.n):
            self.procs.append(subprocess.Popen([sys.executable, "-c", "while True: pass"]))
        return self

    def __exit__(self, *exc: object) -> None:
        for p in self.procs:
            p.kill()
        for p in self.procs:
            p.wait(timeout=10)


#: what the ROS 2 wheels' start-up bootstrap of THIS interpreter put into the environment: inherited, the clone's
#: own interpreter would skip its bootstrap and load this venv's ROS libraries (with another Python: a crash)
_INHERITED_BY_MISTAKE = ("LD_LIBRARY_PATH", "_ROS_WHEELS_BOOTSTRAP_COMPLETE", "AMENT_PREFIX_PATH", "PYTHONPATH")


def clean_env() -> dict[str, str]:
    """The environment for the fresh clone's make: this one without what this venv's bootstrap set."""
    return {k: v for k, v in os.environ.items() if k not in _INHERITED_BY_MISTAKE}


def run_logged(cmd: list[str], cwd: Path, log: Path, timeout: float) -> tuple[int, float]:
    t0 = time.monotonic()
    with open(log, "ab") as f:
        f.write(f"$ {shlex.join(cmd)}\n".encode())
        f.flush()
        try:
            rc = subprocess.run(
                cmd, cwd=cwd, stdout=f, stderr=subprocess.STDOUT, timeout=timeout, env=clean_env()
            ).returncode
        except subprocess.TimeoutExpired:
            rc = -1
    return rc, round(time.monotonic() - t0, 1)


def record_run(a: argparse.Namespace) -> dict[str, Any]:
    with tempfile.TemporaryDirectory(prefix="vs_test_run_") as tmp:
        clone, log, junit = Path(tmp) / "vs-suite", Path(tmp) / "run.log", Path(tmp) / "junit.xml"
        subprocess.run(["git", "clone", "-q", "--branch", a.ref, a.source, str(clone)], check=True)
        commit = subprocess.run(
            ["git", "-C", str(clone), "rev-parse", "HEAD"], check=True, capture_output=True, text=True
        ).stdout.strip()
        make_vars = [f"PYTHON={a.python}"] if a.python else []
        setup_rc, setup_s = run_logged(["make", "setup", *make_vars], clone, log, a.timeout)
        rec: dict[str, Any] = {"commit": commit, "ref": a.ref, "hog": a.hog, "pytest_args": a.pytest_args}
        rec["python"] = _venv_python(clone)
        rec["ci"] = a.ci
        rec["setup_s"], rec["setup_rc"] = setup_s, setup_rc
        if setup_rc != 0:
            rec.update(rc=setup_rc, passed=0, failed=0, errors=0, skipped=0, failed_ids=[], duration_s=0.0)
            rec["log_tail"] = log.read_text(errors="replace").splitlines()[-20:]
            return rec
        args = f"{a.pytest_args} --junitxml={junit}"
        # --ci: the whole CI entry point (make test, then make lint) instead of make test alone
        cmd = ["env", f"PYTEST_ARGS={args}", *make_vars, ".ci/run"] if a.ci else ["make", "test", f"PYTEST_ARGS={args}"]
        with Hog(a.hog), LoadSampler() as load:
            rc, duration = run_logged(cmd if a.ci else [*cmd, *make_vars], clone, log, a.timeout)
        rec.update(rc=rc, duration_s=duration, load=load.summary())
        if a.ci:  # .ci/run ends with "make test: exit T; make lint: exit L"
            m = re.search(r"make test: exit (\d+); make lint: exit (\d+)", log.read_text(errors="replace"))
            rec["test_rc"], rec["lint_rc"] = (int(m[1]), int(m[2])) if m else (None, None)
        if junit.exists():
            rec.update(junit_counts(junit))
        else:
            rec.update(passed=0, failed=0, errors=0, skipped=0, failed_ids=[])
        rec["ok"] = rc == 0 and not rec["failed"] and not rec["errors"] and rec["passed"] > 0
        if not rec["ok"]:
            rec["log_tail"] = log.read_text(errors="replace").splitlines()[-20:]
        if a.keep_log:
            Path(a.keep_log).write_text(log.read_text(errors="replace"))
        return rec


def _venv_python(clone: Path) -> str | None:
    """The version of the Python the clone's .venv was made with (None when set-up failed before it)."""
    exe = clone / ".venv" / "bin" / "python"
    if not exe.exists():
        return None
    cmd = [str(exe), "-c", "import platform; print(platform.python_version())"]
    out = subprocess.run(cmd, capture_output=True, env=clean_env())
    return out.stdout.decode().strip() or None


def append(path: Path, rec: dict[str, Any], command: list[str]) -> None:
    runs = read_result(path)["figures"]["runs"] if path.exists() else []
    prov = provenance()
    rec = {"date": prov["date"], "host": prov["host"], "cores": prov["cores"], "cpu_model": prov["cpu_model"], **rec}
    write_result(path, {"runs": [*runs, rec]}, command=command)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--source", default=str(REPO), help="repository to clone (default: this one)")
    ap.add_argument("--ref", default="main", help="branch to clone (default main)")
    ap.add_argument("--hog", type=int, default=0, metavar="N", help="busy-loop processes beside the run")
    ap.add_argument("--pytest-args", default="-q", help="PYTEST_ARGS for make test (default -q)")
    ap.add_argument("--python", help="the Python to set up with (make's PYTHON=, e.g. a python3.12)")
    ap.add_argument("--ci", action="store_true", help="run .ci/run (make test, then make lint) instead of make test")
    ap.add_argument("--timeout", type=float, default=7200.0, help="wall seconds for make setup / make test each")
    ap.add_argument("--out", type=Path, default=RUNS, help=f"records file (default {RUNS.relative_to(REPO)})")
    ap.add_argument("--keep-log", metavar="FILE", help="copy the run's log here")
    a = ap.parse_args(argv)
    if a.hog < 0:
        ap.error("--hog must be >= 0")
    rec = record_run(a)
    append(a.out, rec, ["scripts/test_runs.py", *(argv if argv is not None else sys.argv[1:])])
    print(json.dumps({k: v for k, v in rec.items() if k != "log_tail"}))
    return 0 if rec.get("ok") else 1


if __name__ == "__main__":
    raise SystemExit(main())
