"""CPU of one GA generation, this tree's vs_recognition (B) against another commit's (A), interleaved in one
process: the "GA" stage of ``bench_budget.py`` (``Recogniser.step`` minus the MFF shift) while tracking E1
in lockstep, and the same on a converged still scene.

A is ``git archive BASE vs_recognition`` unpacked as the package ``vs_recognition_base`` beside this tree's
(the same vs_interfaces, vs_sim, rig and frames). Both recognisers (default configuration: the rods
model, population ``--population``, seed 0) get every frame; the order A-B / B-A alternates frame by frame;
each step is timed with its thread's CPU time (time.thread_time_ns) and the MFF shift inside it
(``OneStepGA.shift``) is timed the same way and subtracted, as bench_budget's GA stage leaves it out. The
servo is driven by B's estimate (A sees the same frames). Reported: per estimator the median and mean GA ms
and the paired ratio B / A (median of the per-frame ratios), and whether A and B gave the same estimates
(pose, fitness, population fitness) on every frame.

    .venv/bin/python benchmarks/bench_ga_step.py --base main      # -> benchmarks/results/ga_step.json

The machine may be loaded: read the ratios; the milliseconds are thread CPU time under that load. OpenCV's
worker threads (``--opencv-threads``; the node's ``opencv_threads`` is 1) are not in the calling thread's
CPU time: with its default, bench_budget's, part of the remaps is not counted.
"""

from __future__ import annotations

import argparse
import importlib
import io
import subprocess
import sys
import tarfile
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
RESULT = ROOT / "benchmarks" / "results" / "ga_step.json"


def load_base(rev: str, into: Path):
    """The package vs_recognition at ``rev``, importable as ``vs_recognition_base`` (its relative imports
    stay inside it)."""
    tar = subprocess.run(["git", "archive", rev, "vs_recognition"], cwd=ROOT, check=True, capture_output=True).stdout
    with tarfile.open(fileobj=io.BytesIO(tar)) as t:
        t.extractall(into, filter="data")
    (into / "vs_recognition").rename(into / "vs_recognition_base")
    sys.path.insert(0, str(into))
    return importlib.import_module("vs_recognition_base.recogniser"), importlib.import_module("vs_recognition_base.ga")


class Timed:
    """A recogniser whose step is timed (thread CPU) with its MFF shift timed apart."""

    def __init__(self, rec):
        self.rec = rec
        self.ga_ns: list[int] = []
        self.shift_ns = 0
        shift = rec.ga.shift

        def timed_shift(fn):
            t0 = time.thread_time_ns()
            shift(fn)
            self.shift_ns += time.thread_time_ns() - t0

        rec.ga.shift = timed_shift

    def step(self, *args, **kwargs):
        self.shift_ns = 0
        t0 = time.thread_time_ns()
        est = self.rec.step(*args, **kwargs)
        self.ga_ns.append(time.thread_time_ns() - t0 - self.shift_ns)
        return est


def same(a, b, fit_a: np.ndarray, fit_b: np.ndarray) -> bool:
    """The two estimates and the two populations' fitness are equal bit for bit."""
    return bool(
        np.array_equal(a.psi, b.psi)
        and a.fitness == b.fitness
        and a.valid == b.valid
        and a.reseeded == b.reseeded
        and np.array_equal(fit_a, fit_b)
    )


def run_pair(recs, frames_iter, warmup: int):
    """Step both recognisers on every frame of ``frames_iter`` (alternating the order); yields B's estimate and
    whether A and B agreed on every frame so far."""
    identical = True
    for k, (args, kwargs) in enumerate(frames_iter):
        ests: list = [None, None]
        for i in (0, 1) if k % 2 == 0 else (1, 0):
            ests[i] = recs[i].step(*args, **kwargs)
        if k < warmup:
            for r in recs:
                r.ga_ns.pop()
        identical &= same(ests[0], ests[1], recs[0].rec.ga.fitness, recs[1].rec.ga.fitness)
        yield ests[1], identical


def summary(recs) -> dict:
    a, b = (np.asarray(r.ga_ns, dtype=float) * 1e-6 for r in recs)
    return {
        "generations": int(a.size),
        "a_ms_median": float(np.median(a)),
        "b_ms_median": float(np.median(b)),
        "a_ms_mean": float(np.mean(a)),
        "b_ms_mean": float(np.mean(b)),
        "ratio_b_over_a_median_of_pairs": float(np.median(b / a)),
        "ratio_of_means": float(np.mean(b) / np.mean(a)),
    }


def measure_e1(mods, frames: int, population: int, warmup: int) -> dict:
    from vs_interfaces.contract import JOINT_NAMES
    from vs_interfaces.kinematics import ArmKinematics
    from vs_interfaces.paper import E1_GOAL_C_PSI_M, E1_START_C_PSI_M
    from vs_interfaces.params import resolve
    from vs_recognition import mff as mff_core
    from vs_servo import params as SP
    from vs_servo.control import ServoController, ServoParams
    from vs_servo.goals import ConstantGoal
    from vs_sim.core import SimConfig, Simulator, marker_pose_from_start

    sim = Simulator(SimConfig(clock_mode="lockstep"))
    kin = ArmKinematics()
    recs = [
        Timed(rec_mod.Recogniser(sim.rig, ga_mod.GAConfig(population=population, seed=0))) for rec_mod, ga_mod in mods
    ]
    values = resolve(SP.SPECS, {})
    ctrl = ServoController(ServoParams.from_values(values, kin.lower, kin.upper, kin.velocity_limits), kin.w_J_c)
    goal = ConstantGoal(E1_GOAL_C_PSI_M)
    sim.set_marker_pose(marker_pose_from_start(E1_START_C_PSI_M))
    q_dot_d = np.zeros(7)
    state = {"prev": None}
    identical = True
    try:

        def frames_iter():
            for _ in range(frames):
                sim.submit_command(sim.time_ns(), list(JOINT_NAMES), q_dot_d)
                sim.advance_to_next_frame()
                frame = sim.render_frame()
                q, q_dot = frame.joints.q, frame.joints.q_dot
                motion = None
                if state["prev"] is not None:
                    motion = mff_core.Motion(
                        kin.w_T_c(q).rotation, kin.w_J_c(q), q_dot, (frame.stamp_ns - state["prev"]) * 1e-9
                    )
                state["prev"] = frame.stamp_ns
                state["frame"] = frame
                yield (frame.left, frame.right, motion), {"stamp_s": frame.stamp_ns * 1e-9, "w_T_c": kin.w_T_c(q)}

        for est, identical in run_pair(recs, frames_iter(), warmup):
            frame = state["frame"]
            q = frame.joints.q
            t = frame.stamp_ns * 1e-9
            w_T_c = kin.w_T_c(q)
            result = ctrl.step(
                est.c_T_m, t, goal.sample(t), q, w_T_c.rotation, kin.w_J_c(q), valid=est.valid, fitness=est.fitness
            )
            q_dot_d = np.asarray(result.q_dot_d, dtype=float)
    finally:
        sim.close()
    return {**summary(recs), "identical_estimates": identical}


def measure_still(mods, frames: int, population: int, warmup: int) -> dict:
    from vs_interfaces.paper import E1_START_C_PSI_M
    from vs_sim.core import SimConfig, Simulator, marker_pose_from_start

    sim = Simulator(SimConfig(clock_mode="lockstep"))
    sim.set_marker_pose(marker_pose_from_start(E1_START_C_PSI_M))
    frame = sim.render_frame()
    sim.close()
    recs = [
        Timed(rec_mod.Recogniser(sim.rig, ga_mod.GAConfig(population=population, seed=0))) for rec_mod, ga_mod in mods
    ]
    identical = True
    for _, identical in run_pair(recs, (((frame.left, frame.right), {}) for _ in range(frames)), warmup):
        pass
    return {**summary(recs), "identical_estimates": identical}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--base", default="main", help="the commit A is taken from")
    ap.add_argument("--frames", type=int, default=400, help="E1 frames (and still-scene generations)")
    ap.add_argument("--warmup", type=int, default=80, help="first frames not counted (the search from scratch)")
    ap.add_argument("--population", type=int, default=100)
    ap.add_argument("--opencv-threads", type=int, default=None, help="cv2.setNumThreads (default: OpenCV's own)")
    ap.add_argument("--out", type=Path, default=RESULT)
    a = ap.parse_args(argv)
    if a.opencv_threads is not None:
        import cv2

        cv2.setNumThreads(a.opencv_threads)
    from vs_interfaces.provenance import LoadSampler, write_result

    base = subprocess.run(["git", "rev-parse", a.base], cwd=ROOT, check=True, capture_output=True, text=True)
    with tempfile.TemporaryDirectory() as tmp:
        base_mods = load_base(a.base, Path(tmp))
        from vs_recognition import ga, recogniser

        mods = [base_mods, (recogniser, ga)]
        with LoadSampler() as load:
            figures = {
                "base": base.stdout.strip(),
                "population": a.population,
                "opencv_threads": a.opencv_threads,
                "warmup_frames": a.warmup,
                "e1_lockstep": measure_e1(mods, a.frames, a.population, a.warmup),
                "still_converged": measure_still(mods, a.frames, a.population, a.warmup),
                "note": "A = vs_recognition at base, B = this tree; thread CPU time of Recogniser.step minus the "
                "MFF shift, A and B interleaved frame by frame in one process (order alternating)",
            }
    write_result(a.out, figures, load=load, command=sys.argv)
    for name in ("e1_lockstep", "still_converged"):
        f = figures[name]
        print(
            f"{name}: A {f['a_ms_median']:.3f} ms (mean {f['a_ms_mean']:.3f}), B {f['b_ms_median']:.3f} ms "
            f"(mean {f['b_ms_mean']:.3f}), B/A {f['ratio_b_over_a_median_of_pairs']:.3f} "
            f"(of means {f['ratio_of_means']:.3f}), identical {f['identical_estimates']}"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
