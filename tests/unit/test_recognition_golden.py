"""vs_recognition's fitness and GA give exactly (np.array_equal) the outputs recorded in
tests/unit/data/recognition_golden.npz: F, G, the per-ball match and the per-camera ball terms of fixed
populations on fixed stereo pairs, and short seeded GA trajectories (estimate, F and selection of the
whole population, every generation).

The pairs are vs_sim Simulator renders (stored in the file, so a change of the renderer does not change
this test): the E1 start, two poses where balls hide parts of each other and rods cover balls (one where
another ball's rod runs in front of a ball) and the E1 goal, the last two seen from other arm poses. The
populations: a seeded GA's first (uniform over the search box) and Gaussian perturbations of the true
pose, plus, on some pairs, other fitness configurations (self_occlusion balls / none, nearest
interpolation, the circle silhouette, a lens with distortion) and a population of 400.

A change that is meant to keep every output regenerates nothing; one that changes them on purpose
regenerates the file (``.venv/bin/python tests/unit/test_recognition_golden.py``) and says why.

Exact equality holds on a machine whose BLAS rounds the fitness's float32 matrix products as the recording
machine's did (the file keeps a probe of them, ``blas_probe``: a fixed product, whose bytes depend on the kernel
the BLAS picks for the CPU, with or without fused multiply-adds). Elsewhere the same outputs are held to within
their float32 rounding (F, G and the ball terms to 1e-5) and the trajectories to what they show: the same first
generation, and the last estimates within 2 mm and 0.002 of the recorded ones.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

DATA = Path(__file__).resolve().parent / "data" / "recognition_golden.npz"

#: (c_psi_m at the frame, arm offset from q_start [rad] or None); see the module docstring
FRAMES = [
    ((-0.07, 0.07, 1.0, 0.1, -0.2, 0.12), None),  # E1_START_C_PSI_M
    ((0.071, -0.054, 1.184, 0.05, -0.347, 0.092), None),  # balls overlap, own rods cover balls
    ((-0.038, 0.076, 0.803, 0.33, -0.156, -0.245), (0.1, -0.05, 0.0, 0.08, 0.0, -0.1, 0.2)),  # another's rod
    ((0.0, 0.010, 0.900, 0.0, 0.0, 0.0), (-0.15, 0.1, 0.05, -0.1, 0.05, 0.1, -0.3)),  # E1_GOAL_C_PSI_M
]
NEAR_SIGMA = np.array([0.01, 0.01, 0.02, 0.03, 0.03, 0.03])
#: edge cases added to frame 0's near population: off both images, at the smallest depth, one ball off one image
EDGE = np.array([[5.0, 5.0, 1.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.06, 0.0, 0.0, 0.0], [0.33, 0.0, 0.9, 0.0, 0.0, 0.0]])
#: (name, frame, FitnessConfig overrides, lens D or None, population)
VARIANTS = [
    ("balls", 1, {"self_occlusion": "balls"}, None, "near"),
    ("none", 1, {"self_occlusion": "none"}, None, "near"),
    ("nearest", 2, {"interpolation": "nearest"}, None, "near"),
    ("circle", 2, {"silhouette": "circle"}, None, "near"),
    ("distorted", 1, {}, (-0.05, 0.01, 0.0, 0.0, 0.0), "near"),
    ("distorted_box", 0, {}, (-0.05, 0.01, 0.0, 0.0, 0.0), "box"),
    ("pop400", 1, {}, None, "near400"),
]
#: (name, frame, GA seed, start: "box" (the GA's own) or "near" (round the true pose))
TRAJECTORIES = [("fresh_e1", 0, 3, "box"), ("near_overlap", 1, 2, "near"), ("near_other_rod", 2, 3, "near")]
GENERATIONS = 30


def render_frames() -> list[tuple[np.ndarray, np.ndarray]]:
    from vs_sim.core import SimConfig, Simulator, marker_pose_from_start

    sim = Simulator(SimConfig(clock_mode="lockstep", width=320, height=240))
    out = []
    try:
        for psi, dq in FRAMES:
            q = sim.q_start if dq is None else sim.q_start + np.asarray(dq)
            sim.reset(q)
            sim.set_marker_pose(marker_pose_from_start(psi, q))
            frame = sim.render_frame()
            out.append((frame.left, frame.right))
    finally:
        sim.close()
    return out


def populations(frame: int) -> dict[str, np.ndarray]:
    from vs_recognition.ga import GAConfig, OneStepGA

    truth = np.asarray(FRAMES[frame][0])
    rng = np.random.default_rng([frame, 11])
    near = truth + rng.standard_normal((100, 6)) * NEAR_SIGMA
    near[0] = truth
    if frame == 0:
        near[-len(EDGE) :] = EDGE
    ga = OneStepGA(GAConfig(seed=10 + frame))
    near400 = truth + rng.standard_normal((400, 6)) * NEAR_SIGMA
    return {"box": ga.population, "near": ga.constrain(near), "near400": ga.constrain(near400)}


def rig_of(frames_rig, lens):
    from vs_interfaces.camera import StereoRig

    if lens is None:
        return frames_rig
    cam = frames_rig.camera
    return StereoRig(dataclasses.replace(cam, D=tuple(lens)), frames_rig.baseline)


def fitness_cases(rig, frames) -> dict[str, np.ndarray]:
    from vs_recognition.fitness import Fitness, FitnessConfig

    out: dict[str, np.ndarray] = {}
    default = Fitness(rig)
    cases = [(f"f{i}_{p}", i, default, p) for i in range(len(frames)) for p in ("box", "near")]
    for name, i, over, lens, p in VARIANTS:
        cases.append((f"v_{name}", i, Fitness(rig_of(rig, lens), FitnessConfig(**over)), p))
    for name, i, fit, p in cases:
        psi = populations(i)[p]
        F, G, balls = fit.evaluate(psi, *frames[i])
        out[f"{name}/psi"] = psi
        out[f"{name}/F"] = F
        out[f"{name}/G"] = G
        out[f"{name}/balls"] = balls
        out[f"{name}/terms"] = fit.ball_terms(psi, *frames[i])
    return out


def trajectories(rig, frames) -> dict[str, np.ndarray]:
    from vs_recognition.ga import GAConfig
    from vs_recognition.recogniser import Recogniser

    out: dict[str, np.ndarray] = {}
    for name, i, seed, start in TRAJECTORIES:
        rec = Recogniser(rig, GAConfig(population=100, seed=seed))
        if start == "near":
            rng = np.random.default_rng([seed, 7])
            truth = np.asarray(FRAMES[i][0])
            rec.ga.population = rec.ga.constrain(truth + rng.uniform(-1.0, 1.0, (100, 6)) * 2.0 * NEAR_SIGMA)
        rows: dict[str, list] = {"psi": [], "fitness": [], "valid": [], "F": [], "selection": [], "reseeded": []}
        for _ in range(GENERATIONS):
            est = rec.step(*frames[i])
            rows["psi"].append(est.psi)
            rows["fitness"].append(est.fitness)
            rows["valid"].append(est.valid)
            rows["reseeded"].append(est.reseeded)
            rows["F"].append(rec.ga.fitness.copy())
            rows["selection"].append(rec.ga.selection.copy())
        for k, v in rows.items():
            out[f"t_{name}/{k}"] = np.asarray(v)
        out[f"t_{name}/population"] = rec.ga.population
    return out


def record(frames) -> dict[str, np.ndarray]:
    from vs_sim.core import SimConfig, Simulator

    sim = Simulator(SimConfig(clock_mode="lockstep", width=320, height=240))
    rig = sim.rig
    sim.close()
    return {**fitness_cases(rig, frames), **trajectories(rig, frames)}


def blas_probe() -> np.ndarray:
    """A float32 product shaped like the fitness's sample maps ((N, 3) coefficients times the (3, S) pattern):
    its bytes tell whether this BLAS rounds such products as the recording machine's did."""
    rng = np.random.default_rng(5)
    a = (rng.standard_normal((300, 3)) * [300.0, 20.0, 20.0]).astype(np.float32)
    b = np.vstack([np.ones(256), rng.uniform(-1.3, 1.3, (2, 256))]).astype(np.float32)
    return a @ b


def write() -> None:
    frames = render_frames()
    images = {f"frame{i}/{side}": img for i, pair in enumerate(frames) for side, img in zip(("left", "right"), pair)}
    DATA.parent.mkdir(exist_ok=True)
    np.savez_compressed(DATA, **images, **record(frames), blas_probe=blas_probe())


@pytest.fixture(scope="module")
def golden():
    with np.load(DATA) as z:
        data = {k: z[k] for k in z.files}
    frames = [(data[f"frame{i}/left"], data[f"frame{i}/right"]) for i in range(len(FRAMES))]
    return data, record(frames)


def test_every_recorded_output_is_reproduced_exactly(golden):
    data, now = golden
    assert set(now) <= set(data)
    if np.array_equal(blas_probe(), data["blas_probe"]):  # this BLAS rounds as the recording machine's did
        different = [k for k in sorted(now) if not np.array_equal(now[k], data[k])]
        assert not different, f"differ from {DATA.name}: {different}"
        return
    for k in sorted(now):  # another BLAS: float32 rounding apart, the same outputs and the same behaviour
        if k.startswith("t_"):
            continue
        np.testing.assert_allclose(now[k], data[k], rtol=0, atol=1e-5, err_msg=k)
    for name, *_ in TRAJECTORIES:
        t = f"t_{name}/"
        np.testing.assert_allclose(now[t + "psi"][0], data[t + "psi"][0], atol=1e-6, err_msg=name)
        err = np.abs(now[t + "psi"][-1] - data[t + "psi"][-1])
        assert np.all(err[:3] < 0.002) and np.all(err[3:] < 0.002), (name, err)
        assert bool(now[t + "valid"][-1]) == bool(data[t + "valid"][-1]), name


def test_the_cases_exercise_what_they_are_for(golden):
    """The overlap pairs do hide balls and rods in the model (else the file would not test those paths), the
    fresh GA searches (a whole image scored per generation) and converges within its generations, and the near
    starts converge."""
    from vs_recognition.fitness import ROD, Fitness

    data, _ = golden
    from vs_sim.core import SimConfig, Simulator

    sim = Simulator(SimConfig(clock_mode="lockstep", width=320, height=240))
    fit = Fitness(sim.rig)
    sim.close()
    ch = [fit.channels(fit.project(data[f"f{i}_near/psi"][:1])) for i in (1, 2)]
    assert ch[0] is not None and ch[1] is not None
    assert np.count_nonzero((ch[0] != np.arange(3)[:, None]) & (ch[0] != ROD)) > 100  # a ball hides another
    assert np.count_nonzero(ch[0] == ROD) > 5  # its own rod covers a ball
    # another ball's rod runs across a ball: more of its points than a ball's own rod covers (at most about 15)
    assert np.count_nonzero(ch[1] == ROD, axis=-1).max() > 30
    assert data["t_fresh_e1/valid"][-1] and not data["t_fresh_e1/valid"][0]
    assert data["t_near_overlap/valid"][-1] and data["t_near_other_rod/valid"][-1]


if __name__ == "__main__":
    write()
    print(f"wrote {DATA}")
