"""`make bench`: the suite's benchmarks in turn, each within its own time budget, <= 15 minutes in all.

    .venv/bin/python benchmarks/run_all.py            # short settings (what `make bench` runs), <= 15 min
    .venv/bin/python benchmarks/run_all.py --full     # each script's full settings (~45 min)
    .venv/bin/python benchmarks/run_all.py --only bench_goals.py,bench_budget.py

Run it on a quiet machine (2 cores: other load changes every wall-clock figure); each script records the load
average it saw. The scripts that write JSON (benchmarks/results/) and generated docs: bench_goals.py (goals.json
+ the README's goals table), bench_budget.py (budget.json + docs/performance.md), bench_render_options.py
(render_options.json + docs/performance.md), bench_render_identity.py (render_identity.json + docs/performance.md);
the others print their figures. A script that overruns its budget is stopped (SIGINT to its process group, then
SIGKILL) and the run fails. Not run here (each has its own README command): bench_graph (bench_goals runs the
graph through it), bench_figures_isolation, bench_recorder (~5 min), and the reproduction-length experiments
bench_bias, bench_feedforward, bench_mff_presets, bench_robustness, bench_still_camera, bench_camera_effects,
bench_viz_cost, bench_load, bench_fresh_ga.
"""

from __future__ import annotations

import argparse
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

from vs_interfaces.provenance import wait_until_quiet

HERE = Path(__file__).resolve().parent

#: (script, short args, full args, budget in seconds of the short run: about twice its quiet-machine time)
PLAN: list[tuple[str, list[str], list[str], float]] = [
    ("bench_sim.py", [], [], 25),
    ("bench_servo.py", [], [], 25),
    ("bench_mobile.py", [], [], 25),
    ("bench_recognition.py", ["--only", "speed", "--quick"], [], 15),
    ("bench_render_options.py", ["--pairs", "3", "--write-docs"], ["--write-docs"], 20),
    ("bench_budget.py", ["--frames", "90", "--write-docs"], ["--write-docs"], 15),
    ("bench_render_identity.py", ["--duration", "4"], [], 60),
    # the goals: the graph in lockstep (with the baseline's interleaved), at 640x480, realtime x 3 (and one of
    # the baseline), the demo of both: ~10 min
    ("bench_goals.py", ["--lockstep-s", "20"], [], 655),
]
#: seconds to wait at most, before a script whose figures are absolute, for the load average to say quiet
#: (it trails by a minute: the previous benchmark's own load would count as 'other load' otherwise)
SETTLE_S = {"bench_goals.py": 60.0}
TOTAL_BUDGET_S = 15 * 60


def run(script: str, args: list[str], budget: float | None) -> tuple[int, float]:
    """Run one script in its own process group; stop it at ``budget`` seconds. (return code, seconds)"""
    t0 = time.monotonic()
    proc = subprocess.Popen([sys.executable, str(HERE / script), *args], start_new_session=True)
    try:
        code = proc.wait(timeout=budget)
    except subprocess.TimeoutExpired:
        print(f"[run_all] {script} overran its budget of {budget:.0f} s: stopping it", flush=True)
        os.killpg(proc.pid, signal.SIGINT)  # vs-run stops its node processes on SIGINT
        try:
            proc.wait(timeout=20)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
        code = 124
    return code, time.monotonic() - t0


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--full", action="store_true", help="each script's full settings, no time budget")
    ap.add_argument("--only", help="comma list of scripts to run (of the plan)")
    a = ap.parse_args(argv)
    assert sum(b for *_, b in PLAN) + sum(SETTLE_S.values()) <= TOTAL_BUDGET_S
    only = set(a.only.split(",")) if a.only else None
    t0 = time.monotonic()
    summary = []
    for script, short, full, budget in PLAN:
        if only is not None and script not in only:
            continue
        args = full if a.full else short
        if script in SETTLE_S:
            waited = wait_until_quiet(SETTLE_S[script])
            print(f"[run_all] waited {waited:.0f} s for the load average to settle before {script}", flush=True)
        print(f"\n===== {script} {' '.join(args)} (budget {'none' if a.full else f'{budget:.0f} s'}) =====", flush=True)
        code, took = run(script, args, None if a.full else budget)
        summary.append((script, code, took))
    print("\n===== summary =====")
    for script, code, took in summary:
        print(f"{script:26s} {'ok' if code == 0 else f'FAILED ({code})':12s} {took:6.0f} s")
    print(f"total {time.monotonic() - t0:.0f} s (budget {TOTAL_BUDGET_S} s)")
    return 0 if all(code == 0 for _, code, _ in summary) else 1


if __name__ == "__main__":
    sys.exit(main())
