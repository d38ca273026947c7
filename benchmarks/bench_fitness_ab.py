"""Paired A B A B CPU of ``Fitness.evaluate`` at another commit's ``vs_recognition/fitness.py`` (A) and this
tree's (B), on the same population and the same still pair (the cost bench's pose, 1.1 m, tracking), plus
the largest difference of their (F, G, ball match) outputs.

    .venv/bin/python benchmarks/bench_fitness_ab.py --base 5fbd700   # -> results/fitness_ab.json

A is loaded from ``git show BASE:vs_recognition/fitness.py`` as a module beside this tree's (same model,
params, rig); the ratio B / A is taken pair by pair (process CPU time, ``block`` evaluations each, ``pairs``
times), so read the ratio, not the milliseconds, on a loaded machine.
"""

from __future__ import annotations

import argparse
import importlib.util
import subprocess
import sys
import tempfile
import time
from dataclasses import fields
from pathlib import Path

import numpy as np
from bench_bias import grid, start_near

from vs_interfaces.provenance import LoadSampler, write_result
from vs_interfaces.se3 import psi_to_se3
from vs_recognition import presets
from vs_recognition.recogniser import Recogniser
from vs_sim.scene import MarkerScene

HERE = Path(__file__).resolve().parent
RESULT = HERE / "results" / "fitness_ab.json"


def load_base(rev: str):
    src = subprocess.run(
        ["git", "show", f"{rev}:vs_recognition/fitness.py"], cwd=HERE.parent, check=True, capture_output=True, text=True
    ).stdout
    path = Path(tempfile.mkdtemp()) / "fitness_base.py"
    path.write_text(src)
    spec = importlib.util.spec_from_file_location("vs_recognition.fitness_base", path)
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod
    spec.loader.exec_module(mod)
    return mod


def measure(base: str, pairs: int, block: int) -> dict:
    old = load_base(base)
    rows = []
    with MarkerScene() as scene:
        pose = grid((1.1,))[0]
        images = scene.render(psi_to_se3(pose["psi"]))
        for population in (100, 400):
            ga, fit = presets.configs("suite", seed=0, population=population)
            rec = Recogniser(scene.rig, ga, fit)
            start_near(rec, pose["psi"], 0)
            for _ in range(10):
                rec.step(*images)
            psi = rec.ga.population.copy()
            a = old.Fitness(scene.rig, old.FitnessConfig(**{f.name: getattr(fit, f.name) for f in fields(fit)}))
            b = rec.fitness
            diff = max(float(np.abs(x - y).max()) for x, y in zip(a.evaluate(psi, *images), b.evaluate(psi, *images)))
            ms: list[list[float]] = [[], []]
            for _ in range(pairs):
                for f, t in zip((a, b), ms):
                    t0 = time.process_time()
                    for _ in range(block):
                        f.evaluate(psi, *images)
                    t.append((time.process_time() - t0) / block * 1e3)
            ta, tb = np.array(ms[0]), np.array(ms[1])
            r = tb / ta
            rows.append(
                {
                    "population": population,
                    "ms_base": float(np.median(ta)),
                    "ms_this": float(np.median(tb)),
                    "ratio_median": float(np.median(r)),
                    "ratio_min": float(r.min()),
                    "ratio_max": float(r.max()),
                    "max_abs_output_difference": diff,
                }
            )
            print(f"  population {population}: {rows[-1]}", flush=True)
    return {"base": base, "rows": rows, "pairs": pairs, "block": block}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--base", required=True, help="the commit whose vs_recognition/fitness.py is A")
    ap.add_argument("--pairs", type=int, default=10)
    ap.add_argument("--block", type=int, default=20)
    a = ap.parse_args()
    with LoadSampler() as load:
        figures = measure(a.base, a.pairs, a.block)
    write_result(RESULT, figures, load=load, command=sys.argv)
    print(f"wrote {RESULT}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
