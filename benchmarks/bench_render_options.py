"""Renderer candidates (issue #15): the stereo pair the simulator renders now vs cheaper scenes, as CPU-time
ratios measured interleaved (A B A B, thread CPU time, so other processes on a loaded machine matter less), and
whether each candidate keeps the image (marker pixels and the whole image compared with the current render).

Candidates, each a separate PyBullet DIRECT client holding what the cameras can see (rendered from the same
head poses as vs_sim's Simulator at q_E0 with the marker at the E1 start, and at a few poses around it):

    render_only   the current floor (``floor_visual``) + the marker, no arm links (the hand cameras never see them)
    floor_quad    the floor as one 2-triangle quad (its top face), no arm
    floor_grid20  the floor as a 20 x 20 grid of quads (smaller triangles: less bounding-box scan), no arm
    no_floor      the marker alone (NOT image-preserving: the cost of the floor, for reference)

and ``simulator``: vs_sim's Simulator with one floor mode against another (SimConfig.floor = vs-sim
render_floor: box -> tiled, tiled -> painted), pair by pair, with the images compared at the same poses.

    .venv/bin/python benchmarks/bench_render_options.py      # -> benchmarks/results/render_options.json
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np
import pinocchio as pin
import pybullet as p

ROOT = Path(__file__).resolve().parents[1]


def _floor_grid(client: int, n: int) -> None:
    """The 10 m floor's top face as an n x n grid of quads at z = 0 (vs_sim.scene.floor_visual), a body of its own."""
    from vs_sim.scene import floor_visual

    p.createMultiBody(0.0, -1, floor_visual(client, (5.0, 5.0, 0.0), n), physicsClientId=client)


def measure_simulator(
    reps: int, n: int, a_floor: str = "box", b_floor: str = "tiled", *, a_crop: bool = False, b_crop: bool = False
) -> dict:
    """CPU ratio of the real Simulator's stereo render (arm in the world) with floor ``b_floor`` over
    ``a_floor`` (vs-sim render_floor), A B A B, at the E1 start and four head poses around it; the images are
    compared at every pose (max difference, pixels differing by more than 1 grey level). ``*_crop``: keep the
    painted floor's cropped render (``StereoCamera.bounds``; off: the whole image drawn)."""
    from vs_interfaces.paper import E1_START_C_PSI_M
    from vs_sim.core import SimConfig, Simulator, marker_pose_from_start

    sims = [Simulator(SimConfig(floor=a_floor)), Simulator(SimConfig(floor=b_floor))]
    for sim, crop in zip(sims, (a_crop, b_crop)):
        if not crop:
            sim.stereo.bounds = None
    try:
        for sim in sims:
            sim.set_marker_pose(marker_pose_from_start(E1_START_C_PSI_M))
        w_T_c = sims[1].world.w_T_c()
        rng = np.random.default_rng(0)
        poses = [w_T_c] + [
            w_T_c * pin.exp6(pin.Motion(np.r_[rng.normal(0, 0.03, 3), rng.normal(0, 0.15, 3)])) for _ in range(4)
        ]
        max_diff = over_1 = 0
        for pose in poses:
            imgs = [s.stereo.render(s.world.client, pose) for s in sims]
            for a, b in zip(*imgs):
                d = np.abs(a.astype(int) - b.astype(int)).max(axis=2)
                max_diff, over_1 = max(max_diff, int(d.max())), max(over_1, int((d > 1).sum()))

        def cpu(sim) -> float:
            t0 = time.thread_time()
            for _ in range(n):
                sim.stereo.render(sim.world.client, w_T_c)
            return (time.thread_time() - t0) / n

        ratios, a_ms = [], []
        for _ in range(reps):
            a = cpu(sims[0])
            ratios.append(cpu(sims[1]) / a)
            a_ms.append(a * 1e3)
    finally:
        for sim in sims:
            sim.close()
    return {
        "a_floor": a_floor + (" cropped" if a_crop else ""),
        "b_floor": b_floor + (" cropped" if b_crop else ""),
        "cpu_ratio_median": float(np.median(ratios)),
        "cpu_ratio_min": float(np.min(ratios)),
        "cpu_ratio_max": float(np.max(ratios)),
        "a_pair_cpu_ms_median": float(np.median(a_ms)),
        "b_pair_cpu_ms_median": float(np.median(a_ms) * np.median(ratios)),
        "max_image_diff": max_diff,
        "max_pixels_differing_over_1": over_1,
        "poses": len(poses),
        "pairs": reps,
    }


def measure(reps: int, n: int) -> dict:
    from vs_interfaces.paper import E1_START_C_PSI_M
    from vs_sim.core import SimConfig, Simulator, marker_pose_from_start
    from vs_sim.scene import add_environment, add_marker, set_body_pose

    sim = Simulator(SimConfig(floor="tiled"))  # the candidates against the tiled floor, the whole image drawn
    try:
        sim.set_marker_pose(marker_pose_from_start(E1_START_C_PSI_M))
        world = sim.world
        w_T_m = pin.SE3(world.w_T_m)
        clients: dict[str, tuple[int, int]] = {}
        for name in ("render_only", "floor_quad", "floor_grid20", "no_floor"):
            c = p.connect(p.DIRECT)
            if name == "render_only":
                add_environment(c)
            elif name == "floor_quad":
                _floor_grid(c, 1)
            elif name == "floor_grid20":
                _floor_grid(c, 20)
            clients[name] = (c, add_marker(c))
        w_T_c0 = world.w_T_c()
        rng = np.random.default_rng(0)
        poses = [w_T_c0] + [
            w_T_c0 * pin.exp6(pin.Motion(np.r_[rng.normal(0, 0.03, 3), rng.normal(0, 0.05, 3)])) for _ in range(4)
        ]

        def place(m_T: pin.SE3) -> None:
            set_body_pose(world.client, world.marker, m_T)
            for c, body in clients.values():
                set_body_pose(c, body, m_T)

        place(w_T_m)
        marker_px = {}
        diffs: dict[str, dict] = {
            k: {"max_marker_diff": 0, "max_image_diff": 0, "pixels_differing": 0} for k in clients
        }
        for w_T_c in poses:
            ref = sim.stereo.render(world.client, w_T_c)
            place(pin.SE3(np.eye(3), np.array([0.0, 0.0, -50.0])))  # marker out of view: the background alone
            empty = sim.stereo.render(world.client, w_T_c)
            place(w_T_m)
            mask = [np.any(r != e, axis=2) for r, e in zip(ref, empty)]  # the marker's pixels
            marker_px.setdefault("per_pose", []).append([int(m.sum()) for m in mask])
            for k, (c, _) in clients.items():
                img = sim.stereo.render(c, w_T_c)
                d = [np.abs(a.astype(int) - b.astype(int)) for a, b in zip(ref, img)]
                r = diffs[k]
                r["max_marker_diff"] = max(r["max_marker_diff"], *(int(x[m].max()) for x, m in zip(d, mask)))
                r["max_image_diff"] = max(r["max_image_diff"], *(int(x.max()) for x in d))
                r["pixels_differing"] = max(r["pixels_differing"], *(int(np.any(x > 0, axis=2).sum()) for x in d))

        def cpu(client: int) -> float:
            t0 = time.thread_time()
            for _ in range(n):
                sim.stereo.render(client, w_T_c0)
            return (time.thread_time() - t0) / n

        ratios: dict[str, list[float]] = {k: [] for k in clients}
        base_ms = []
        for _ in range(reps):  # A B A B: each candidate against the current render, pair by pair
            for k, (c, _) in clients.items():
                a = cpu(world.client)
                b = cpu(c)
                ratios[k].append(b / a)
                base_ms.append(a * 1e3)
        out = {
            k: {
                "cpu_ratio_median": float(np.median(v)),
                "cpu_ratio_min": float(np.min(v)),
                "cpu_ratio_max": float(np.max(v)),
                **diffs[k],
                "keeps_marker_pixels": diffs[k]["max_marker_diff"] <= 1,
            }
            for k, v in ratios.items()
        }
        for c, _ in clients.values():
            p.disconnect(c)
    finally:
        sim.close()
    return {
        "candidates": out,
        "pairs": reps,
        "renders_per_sample": n,
        "marker_pixels": marker_px,
        "current_pair_cpu_ms_under_load_median": float(np.median(base_ms)),
        "note": "ratio = candidate CPU time / current render CPU time per stereo pair (< 1 is faster); "
        "the machine was loaded: ratios only",
    }


def measure_gil(calls: int = 20) -> dict:
    """Does getCameraImage release Python's GIL (could two threads render the two cameras at once)? A spinner
    thread stamps the time while the main thread renders: the longest stretch of a call without a stamp is
    the part of the call that holds the GIL (measured: the rasterisation; the copy-out at its end does not)."""
    import threading

    from vs_sim.scene import add_environment, add_marker

    c = p.connect(p.DIRECT)
    add_environment(c, floor="tiled")
    add_marker(c)
    ticks: list[float] = []
    stop = threading.Event()

    def spin() -> None:
        while not stop.is_set():
            ticks.append(time.perf_counter())

    old = sys.getswitchinterval()
    sys.setswitchinterval(0.0005)
    th = threading.Thread(target=spin, daemon=True)
    th.start()
    spans = []
    try:
        time.sleep(0.05)
        for _ in range(calls):
            t0 = time.perf_counter()
            p.getCameraImage(320, 240, renderer=p.ER_TINY_RENDERER, flags=p.ER_NO_SEGMENTATION_MASK, physicsClientId=c)
            spans.append((t0, time.perf_counter()))
            time.sleep(0.002)
    finally:
        stop.set()
        th.join()
        sys.setswitchinterval(old)
        p.disconnect(c)
    t = np.asarray(ticks)
    held = []
    for a, b in spans:
        inside = t[(t > a) & (t < b)]
        held.append(float(np.max(np.diff(np.r_[a, inside, b]))) / (b - a))
    return {
        "calls": calls,
        "call_ms_median": float(np.median([1e3 * (b - a) for a, b in spans])),
        "gil_held_fraction_of_call_median": float(np.median(held)),
        "gil_held_fraction_of_call_min": float(np.min(held)),
    }


DOC = ROOT / "docs" / "performance.md"
BLOCK = "bench_render_options"  # <!-- bench_render_options:begin --> ... :end -->


def docs_block(doc: dict) -> str:
    """The renderer table of docs/performance.md from the JSON (render_options.json)."""
    from vs_interfaces.provenance import provenance_line

    f = doc["figures"]
    lines = [
        "| vs_sim Simulator stereo render, B against A (E1 start, arm in the world) | CPU ratio B/A, median "
        "(min-max) | A ms CPU per pair (under load) | images: max difference, pixels > 1 grey level |",
        "|---|---|---|---|",
    ]
    for k, v in f.items():
        if k.startswith("simulator_"):
            lines.append(
                f"| {v['b_floor']} floor against {v['a_floor']} | {v['cpu_ratio_median']:.2f} "
                f"({v['cpu_ratio_min']:.2f}-{v['cpu_ratio_max']:.2f}), {v['pairs']} pairs | "
                f"{v['a_pair_cpu_ms_median']:.1f} | {v['max_image_diff']}, {v['max_pixels_differing_over_1']} at "
                f"{v['poses']} poses |"
            )
    g = f.get("gil")
    lines += [
        "",
        ""
        if g is None
        else f"getCameraImage holds Python's GIL for {100 * g['gil_held_fraction_of_call_median']:.0f} % of each "
        f"call (median of {g['calls']}, min {100 * g['gil_held_fraction_of_call_min']:.0f} %: the rasterisation): "
        "two threads cannot render the two cameras at once.",
        "",
        "A B A B in one process, thread CPU time (`.venv/bin/python benchmarks/bench_render_options.py "
        f"--write-docs` -> `benchmarks/results/render_options.json`; {provenance_line(doc)}). painted = "
        "`render_floor:=painted` (no floor geometry, its pixels painted per view), cropped = TinyRenderer draws only "
        "the rectangle of the marker and of the arm's moving links (`StereoCamera.bounds`); both are the default.",
    ]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--pairs", type=int, default=6)
    ap.add_argument("--renders", type=int, default=8)
    ap.add_argument("--out", type=Path, default=ROOT / "benchmarks" / "results" / "render_options.json")
    ap.add_argument("--write-docs", action="store_true", help="also the table in docs/performance.md")
    ap.add_argument("--docs-only", action="store_true", help="only the docs table from --out")
    a = ap.parse_args(argv)
    from vs_interfaces.provenance import LoadSampler, read_result, replace_block, write_result

    if a.docs_only:
        replace_block(DOC, BLOCK, docs_block(read_result(a.out)))
        return 0

    with LoadSampler() as load:
        figures = measure(a.pairs, a.renders)
        figures["gil"] = measure_gil()
        figures["simulator_tiled_vs_box_floor"] = measure_simulator(2 * a.pairs, a.renders, "box", "tiled")
        figures["simulator_painted_vs_tiled_floor"] = measure_simulator(2 * a.pairs, a.renders, "tiled", "painted")
        figures["simulator_cropped_vs_whole_painted"] = measure_simulator(
            2 * a.pairs, a.renders, "painted", "painted", b_crop=True
        )
        figures["simulator_cropped_painted_vs_tiled"] = measure_simulator(
            2 * a.pairs, a.renders, "tiled", "painted", b_crop=True
        )
    write_result(a.out, figures, load=load, command=sys.argv)
    for k, v in figures["candidates"].items():
        print(
            f"{k:14s} CPU ratio {v['cpu_ratio_median']:.3f} (min {v['cpu_ratio_min']:.3f} max "
            f"{v['cpu_ratio_max']:.3f})  marker diff {v['max_marker_diff']}  image diff {v['max_image_diff']} "
            f"({v['pixels_differing']} px)"
        )
    for k in [k for k in figures if k.startswith("simulator_")]:
        v = figures[k]
        print(
            f"Simulator, {v['b_floor']} / {v['a_floor']} floor: CPU ratio {v['cpu_ratio_median']:.3f} (min "
            f"{v['cpu_ratio_min']:.3f} max {v['cpu_ratio_max']:.3f}), image diff {v['max_image_diff']} "
            f"({v['max_pixels_differing_over_1']} px > 1)"
        )
    print("load", load.summary())
    if a.write_docs:
        replace_block(DOC, BLOCK, docs_block(read_result(a.out)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
