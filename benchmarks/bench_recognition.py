"""vs_recognition figures: speed of one GA generation, accuracy from a random start on images rendered by
vs_sim's camera code, motion feed-forward on a moving hand camera, the baseline beside it, and the node
in lockstep with vs-sim.

    .venv/bin/python benchmarks/bench_recognition.py               # everything (a few minutes)
    .venv/bin/python benchmarks/bench_recognition.py --only speed  # one section: speed|accuracy|mff|node
    .venv/bin/python benchmarks/bench_recognition.py --quick       # fewer poses / repetitions

Speed is measured on one core (the process is pinned to one CPU, OpenCV runs single-threaded); wall-clock
figures depend on the machine's load, so the CPU time of the measuring thread is printed beside them.
Accuracy and MFF figures are deterministic (seeded GA, rendered images).
"""

from __future__ import annotations

import argparse
import os
import time

import cv2
import numpy as np
import pinocchio as pin

from vs_interfaces.kinematics import Q_E0, ArmKinematics
from vs_interfaces.paper import E1_START_C_PSI_M
from vs_interfaces.se3 import psi_to_se3, se3_to_psi
from vs_recognition.fitness import FitnessConfig
from vs_recognition.ga import GAConfig
from vs_recognition.mff import Motion
from vs_recognition.model import project_model
from vs_recognition.recogniser import BaselineRecogniser, Recogniser
from vs_sim.scene import MarkerScene

E1_START = np.array(E1_START_C_PSI_M)
POS_TOL, ANG_TOL = 0.010, 2.0  # "converged": within 10 mm and 2 degrees, and valid, from then on


def pin_one_core() -> str:
    cv2.setNumThreads(1)
    try:
        cpus = sorted(os.sched_getaffinity(0))
        os.sched_setaffinity(0, {cpus[-1]})
        return f"pinned to CPU {cpus[-1]} of {len(cpus)}, OpenCV threads 1"
    except (AttributeError, OSError):
        return "not pinned (no sched_setaffinity), OpenCV threads 1"


def q(xs, p):
    return float(np.percentile(np.asarray(xs), p))


def errors(psi_est, psi_true):
    d = psi_est[:3] - psi_true[:3]
    ang = np.degrees(np.linalg.norm(pin.log3(psi_to_se3(psi_true).rotation.T @ psi_to_se3(psi_est).rotation)))
    return d, float(ang)


# --- speed -------------------------------------------------------------------------------------------------
def time_steps(rec, L, R, n):
    wall, cpu = [], []
    for _ in range(n):
        t0, c0 = time.perf_counter(), time.thread_time()
        rec.step(L, R)
        wall.append(time.perf_counter() - t0)
        cpu.append(time.thread_time() - c0)
    return np.array(wall) * 1e3, np.array(cpu) * 1e3


def bench_speed(quick: bool) -> None:
    print(f"== speed: one generation (MFF off) on a 320x240 stereo pair of the E1 start; {pin_one_core()}")
    n = 150 if quick else 400
    with MarkerScene() as scene:
        L, R = scene.render(psi_to_se3(E1_START))
        print("  population   phase       wall median   p90     CPU median   (ms)")
        for pop in (50, 100, 200, 400):
            rec = Recogniser(scene.rig, GAConfig(population=pop, seed=0))
            w_search, c_search = time_steps(rec, L, R, 30)  # from the random start
            time_steps(rec, L, R, 30)
            w, c = time_steps(rec, L, R, n)  # tracking
            print(
                f"  {pop:10d}   search      {np.median(w_search):8.3f}  {q(w_search, 90):7.3f}  "
                f"{np.median(c_search):9.3f}"
            )
            print(f"  {pop:10d}   tracking    {np.median(w):8.3f}  {q(w, 90):7.3f}  {np.median(c):9.3f}")
        # where the time goes at population 100
        rec = Recogniser(scene.rig, GAConfig(population=100, seed=0))
        time_steps(rec, L, R, 60)
        F, pop = rec.fitness, rec.ga.population
        proj = project_model(pop, scene.rig)
        maps = F.guide_maps(L, R)
        map_u, map_v = F.sample_maps(proj)

        def per_call(fn, reps=n):
            t0 = time.thread_time()
            for _ in range(reps):
                fn()
            return (time.thread_time() - t0) / reps * 1e3

        parts = {
            "score maps of the sampled boxes, both images": lambda: [
                F.box_scores(im, map_u[c], map_v[c]) for c, im in enumerate((L, R))
            ],
            "projection of the population": lambda: project_model(pop, scene.rig),
            "fine terms, both images (boxes + remap + dot)": lambda: F.ball_terms_on(proj, L, R),
            "coarse guide maps (per frame)": lambda: F.guide_maps(L, R),
            "coarse guide reads": lambda: F.guide(proj, maps),
            "GA operators (selection ... re-seeding)": lambda: (
                rec.ga.next_generation(),
                rec.ga.set_fitness(np.full(100, 0.95)),
            ),
        }
        print("  population 100, CPU time per call:")
        for name, fn in parts.items():
            print(f"    {name:42s} {per_call(fn):7.3f} ms")
        base = BaselineRecogniser(scene.rig)
        w, c = time_steps(base, L, R, 100)
        print(
            f"  baseline (segmentation + triangulation + fit + its F) 320x240: wall median {np.median(w):.3f} ms, "
            f"CPU median {np.median(c):.3f} ms"
        )
    with MarkerScene(640, 480) as big:
        L, R = big.render(psi_to_se3(E1_START))
        rec = Recogniser(big.rig, GAConfig(population=100, seed=0))
        time_steps(rec, L, R, 60)
        w, c = time_steps(rec, L, R, n // 2)
        print(
            f"  640x480, population 100, tracking: wall median {np.median(w):.3f} ms, CPU median {np.median(c):.3f} ms"
        )
        base = BaselineRecogniser(big.rig)
        w, c = time_steps(base, L, R, 50)
        print(f"  baseline 640x480: wall median {np.median(w):.3f} ms, CPU median {np.median(c):.3f} ms")


# --- accuracy ----------------------------------------------------------------------------------------------
def working_range_poses(n: int, seed: int = 2024) -> list[np.ndarray]:
    """Depths 0.8-1.4 m, tilts up to 25° about a random axis, the marker centre within the central part of
    the view (all three balls visible)."""
    rng = np.random.default_rng(seed)
    out = []
    depths = np.linspace(0.8, 1.4, n)
    for z in depths:
        while True:
            axis = rng.normal(size=3)
            axis /= np.linalg.norm(axis)
            rot = pin.exp3(np.radians(rng.uniform(0, 25.0)) * axis)
            psi = se3_to_psi(pin.SE3(rot, np.array([rng.uniform(-0.25, 0.25) * z, rng.uniform(-0.15, 0.15) * z, z])))
            out.append(psi)
            break
    return out


def visible(scene, psi) -> bool:
    proj = project_model(psi[None], scene.rig)
    cam = scene.rig.camera
    m = 1.5 * proj.ru[0][None]
    return bool(
        np.all(
            (proj.u[:, 0] > m) & (proj.u[:, 0] < cam.width - m) & (proj.v[:, 0] > m) & (proj.v[:, 0] < cam.height - m)
        )
    )


def run_ga(rig, frames_fn, psi, seed, frames=150, fitness=FitnessConfig()):
    """GA from a random population on frames_fn(k) -> (left, right); returns (history, convergence frame)."""
    rec = Recogniser(rig, GAConfig(seed=seed), fitness)
    hist = []
    for k in range(frames):
        e = rec.step(*frames_fn(k))
        d, ang = errors(e.psi, psi)
        hist.append((d, ang, e.fitness, e.valid))
    good = [np.linalg.norm(d) < POS_TOL and a < ANG_TOL and v for d, a, _, v in hist]
    conv = next((k for k in range(frames) if all(good[k:])), None)
    return hist, conv


def summarize(label, runs, tail_from=60):
    hists, convs = [r[0] for r in runs], [r[1] for r in runs]
    c = np.array([k if k is not None else 10**6 for k in convs])
    n = len(c)
    print(
        f"  {label}: converged (within {POS_TOL * 1e3:.0f} mm / {ANG_TOL:.0f} deg and valid from then on) within "
        f"60 frames: {int(np.sum(c <= 60))}/{n}, within 90: {int(np.sum(c <= 90))}/{n}, within {len(hists[0])}: "
        f"{int(np.sum(c < 10**6))}/{n}; frame of convergence median {np.median(c):.0f}, max "
        f"{'never' if c.max() >= 10**6 else int(c.max())}"
    )
    ok = [h for h, k in zip(hists, c) if k <= tail_from]
    d = np.array([x[0] for h in ok for x in h[tail_from:]])
    a = np.array([x[1] for h in ok for x in h[tail_from:]])
    f = np.array([x[2] for h in ok for x in h[tail_from:]])
    ad, dn = np.abs(d), np.linalg.norm(d, axis=1)
    print(
        f"    runs converged by frame {tail_from}, frames {tail_from}-{len(hists[0]) - 1}: median |error| x "
        f"{np.median(ad[:, 0]) * 1e3:.2f}  y {np.median(ad[:, 1]) * 1e3:.2f}  z {np.median(ad[:, 2]) * 1e3:.2f}  "
        f"|p| {np.median(dn) * 1e3:.2f} mm (p90 {q(dn, 90) * 1e3:.2f}, p90 z {q(ad[:, 2], 90) * 1e3:.2f}); "
        f"orientation median {np.median(a):.3f} deg (p90 {q(a, 90):.3f}); best F median {np.median(f):.3f}, "
        f"min {f.min():.3f}"
    )


def baseline_line(label, sc, poses, renders):
    base = BaselineRecogniser(sc.rig)
    res = []
    for p, (L, R) in zip(poses, renders):
        e = base.step(L, R)
        res.append((errors(e.psi, p), e.valid, e.fitness))
    ok = [r for r in res if r[1]]
    if not ok:
        print(f"  {label}: valid 0/{len(res)}")
        return
    d = np.array([r[0][0] for r in ok])
    a = np.array([r[0][1] for r in ok])
    print(
        f"  {label}: valid {len(ok)}/{len(res)}; median |error| x {np.median(np.abs(d[:, 0])) * 1e3:.2f}  y "
        f"{np.median(np.abs(d[:, 1])) * 1e3:.2f}  z {np.median(np.abs(d[:, 2])) * 1e3:.2f}  |p| "
        f"{np.median(np.linalg.norm(d, axis=1)) * 1e3:.2f} mm (max {np.max(np.linalg.norm(d, axis=1)) * 1e3:.2f}); "
        f"orientation median {np.median(a):.3f} deg (max {a.max():.3f}); its F median "
        f"{np.median([r[2] for r in ok]):.3f}"
    )


def bench_accuracy(quick: bool) -> None:
    from vs_sim.effects import ImageEffects

    n = 8 if quick else 24
    print(
        f"== accuracy: still camera, {n} poses over 0.8-1.4 m, tilts up to 25 deg about random axes, GA from a "
        f"random population (population 100, 150 frames, seed = pose index); images rendered by vs_sim's MarkerScene"
    )
    with MarkerScene() as scene:
        rig = scene.rig
        for z in (0.8, 1.0, 1.2, 1.4):
            print(
                f"  one pixel of disparity at z = {z:.1f} m is worth {rig.depth_per_pixel_disparity(z) * 1e3:.1f} mm "
                f"at 320x240 (fx = {rig.camera.fx:.1f} px, b = {rig.baseline} m), "
                f"{rig.depth_per_pixel_disparity(z) * 500:.1f} mm at 640x480"
            )
        poses = [p for p in working_range_poses(3 * n) if visible(scene, p)][:n]
        renders = [scene.render(psi_to_se3(p)) for p in poses]
        for label, cfg in (
            ("GA 320x240, bilinear (default)", FitnessConfig()),
            ("GA 320x240, nearest-pixel sampling", FitnessConfig(interpolation="nearest")),
        ):
            summarize(
                label,
                [run_ga(rig, lambda k, im=im: im, p, i, fitness=cfg) for i, (p, im) in enumerate(zip(poses, renders))],
            )
        baseline_line("baseline 320x240", scene, poses, renders)
    with MarkerScene(640, 480) as big:
        renders = [big.render(psi_to_se3(p)) for p in poses]
        baseline_line("baseline 640x480", big, poses, renders)
        m = max(4, n // 3)
        summarize(
            f"GA 640x480 (the first {m} poses)",
            [run_ga(big.rig, lambda k, im=im: im, p, i) for i, (p, im) in enumerate(zip(poses[:m], renders))],
        )
    noisy = ImageEffects(noise_std=2.0, brightness_amplitude=0.1, brightness_period=2.0, seed=1)
    m = max(4, n // 3)
    with MarkerScene(effects=noisy) as sc:
        print(
            f"  with vs_sim's 'realistic' image effects (Gaussian noise 2 grey levels, exposure +-10 % over 2 s, "
            f"new noise every frame), the first {m} poses:"
        )
        runs = []
        for i, p in enumerate(poses[:m]):
            T = psi_to_se3(p)
            runs.append(run_ga(sc.rig, lambda k, T=T: sc.render(T, t=k / 30.0), p, i))
        summarize("GA 320x240 realistic", runs)
        baseline_line(
            "baseline 320x240 realistic (one frame each)",
            sc,
            poses[:m],
            [sc.render(psi_to_se3(p), t=0.5) for p in poses[:m]],
        )


# --- motion feed-forward -------------------------------------------------------------------------------------
def sweep(kin, n, v, w_deg, dt, period=2.0):
    """q(t) of a hand sweep, one full period of a cosine velocity profile: peak v [m/s] along x_C and peak
    w_deg [deg/s] about -y_C (turning towards the side it moves to, so the marker stays in view)."""
    qk, qs, qds = Q_E0.copy(), [], []
    for k in range(n):
        c = np.cos(2.0 * np.pi * k * dt / period)
        R = kin.w_T_c(qk).rotation
        twist = c * np.concatenate([R @ np.array([v, 0.0, 0.0]), R @ np.array([0.0, -np.radians(w_deg), 0.0])])
        qd = np.linalg.pinv(kin.w_J_c(qk)) @ twist
        qs.append(qk.copy())
        qds.append(qd)
        qk = qk + qd * dt
    return np.array(qs), np.array(qds)


def bench_mff(quick: bool) -> None:
    dt, n_still, n_move = 1 / 30, 60, 60
    seeds = range(3 if quick else 6)
    kin = ArmKinematics()
    print(
        f"== MFF: still marker at E1's start, hand still for {n_still} frames (convergence), then one 2 s period "
        f"of a cosine hand sweep ({n_move} frames at 30 fps) with known q, q_dot (Eq. 3 with q(t_k-1), "
        f"q_dot(t_k-1)); GA seeds {list(seeds)}; errors over the last {n_move - 10} moving frames"
    )
    with MarkerScene() as scene:
        w_T_m = kin.w_T_c(Q_E0) * psi_to_se3(E1_START)
        still = scene.render_world(kin.w_T_c(Q_E0), w_T_m)
        for v, w_deg in ((0.2, 0.0), (0.0, 20.0), (0.2, 20.0), (0.1, 10.0)):
            qs, qds = sweep(kin, n_move, v, w_deg, dt)
            frames = [scene.render_world(kin.w_T_c(qk), w_T_m) for qk in qs]
            truth = [se3_to_psi(kin.w_T_c(qk).inverse() * w_T_m) for qk in qs]
            res = {}
            for use_mff in (True, False):
                errs, angs, fits, valid = [], [], [], []
                for seed in seeds:
                    rec = Recogniser(scene.rig, GAConfig(seed=seed))
                    for _ in range(n_still):
                        rec.step(*still)
                    for k in range(n_move):
                        qp, qdp = (Q_E0, np.zeros(7)) if k == 0 else (qs[k - 1], qds[k - 1])
                        motion = Motion(kin.w_T_c(qp).rotation, kin.w_J_c(qp), qdp, dt) if use_mff else None
                        e = rec.step(*frames[k], motion)
                        if k >= 10:
                            d, a = errors(e.psi, truth[k])
                            errs.append(np.linalg.norm(d))
                            angs.append(a)
                            fits.append(e.fitness)
                            valid.append(e.valid)
                res[use_mff] = (errs, angs, fits, valid)
            path = np.array([t[:3] for t in truth])
            speed = np.linalg.norm(np.diff(path, axis=0), axis=1).max() / dt
            print(
                f"  peak {v:.1f} m/s + {w_deg:.0f} deg/s (the marker moves up to {np.ptp(path[:, 0]) * 1e3:.0f} mm "
                f"sideways in Σ_C, at up to {speed:.2f} m/s):"
            )
            for use_mff in (True, False):
                errs, angs, fits, valid = res[use_mff]
                print(
                    f"    MFF {'on ' if use_mff else 'off'}: position error median {np.median(errs) * 1e3:6.2f} mm "
                    f"p90 {q(errs, 90) * 1e3:6.2f}; orientation median {np.median(angs):5.2f} deg; mean F "
                    f"{np.mean(fits):.3f}; valid {np.mean(valid) * 100:5.1f} %"
                )


# --- the node in lockstep ------------------------------------------------------------------------------------
def bench_node(quick: bool) -> None:
    from sensor_msgs.msg import JointState

    from vs_interfaces.contract import JOINT_NAMES, TOPICS, qos
    from vs_interfaces.conversions import stamp_to_ns
    from vs_interfaces.msg import PoseEstimate
    from vs_testing import RosGraph

    n = 150 if quick else 300
    print(
        f"== node: vs-sim (lockstep, still target) + vs-recognition, the benchmark answers each estimate with "
        f"q_dot_d = 0 ({n} frames)"
    )
    with RosGraph() as g:
        g.start_node("vs-sim", name="sim")
        g.start_node("vs-recognition", name="rec")
        ests: dict[int, PoseEstimate] = {}
        arrival: dict[int, float] = {}
        pub = g.node.create_publisher(JointState, TOPICS.joint_command, qos("command"))

        def on_est(m):
            t = stamp_to_ns(m.header.stamp)
            if t not in ests:
                ests[t] = m
                arrival[t] = time.perf_counter()
            cmd = JointState(name=list(JOINT_NAMES), velocity=[0.0] * 7)
            cmd.header.stamp = m.header.stamp
            pub.publish(cmd)

        g.node.create_subscription(PoseEstimate, TOPICS.pose_estimate, on_est, qos("state"))
        g.spin_until(lambda: len(ests) >= 1, 120, what="the first estimate")
        t0 = time.perf_counter()
        g.spin_until(lambda: len(ests) >= n, 600, what=f"{n} estimates")
        wall = time.perf_counter() - t0
        ms = [ests[t] for t in sorted(ests)][:n]
        pt = np.array([m.processing_time for m in ms]) * 1e3
        print(
            f"  {n} frames in {wall:.1f} s wall ({(n - 1) / wall:.1f} frames/s through the whole lockstep loop: "
            f"render, DDS, GA, answer); dropped {sum(m.dropped_frames for m in ms)}"
        )
        print(
            f"  PoseEstimate.processing_time (pair complete -> estimate published): median {np.median(pt):.2f} ms, "
            f"p90 {q(pt, 90):.2f} ms, max {pt.max():.2f} ms"
        )
        print(
            f"  fitness of the last 60: mean {np.mean([m.fitness for m in ms[-60:]]):.3f}; valid "
            f"{sum(m.valid for m in ms[-60:])}/60; MFF applied {sum(m.mff_applied for m in ms)}/{n}"
        )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--only", choices=("speed", "accuracy", "mff", "node"))
    ap.add_argument("--quick", action="store_true")
    a = ap.parse_args()
    t0 = time.perf_counter()
    for name, fn in (("speed", bench_speed), ("accuracy", bench_accuracy), ("mff", bench_mff), ("node", bench_node)):
        if a.only in (None, name):
            fn(a.quick)
    print(f"(benchmark took {time.perf_counter() - t0:.0f} s; load average now {os.getloadavg()[0]:.2f})")


if __name__ == "__main__":
    main()
