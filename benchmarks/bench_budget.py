"""Per-stage budget of one frame: where the time of one 30 fps frame goes, per node and stage.

Runs the pure cores in-process, in lockstep, the way the nodes call them, for ``--frames`` frames of E1 (the
arm servoing from the E1 start to the E1 goal):

    vs-sim          physics (Simulator.advance_to_next_frame: 40 steps at 1200 Hz), render (render_frame:
                    TinyRenderer, blur, effects), images to CDR (vs_interfaces.cdr.image x2: the bytes the DDS
                    writer sends)
    vs-recognition  receive (cdr.image_view x2 + image_to_ndarray x2: views of the bytes), GA
                    (Recogniser.step minus MFF: selection, crossover, mutation, fitness), MFF (mff.shift of the
                    population, Eq. 3)
    vs-servo        servo (FK + Jacobian + ServoController.step, Eq. 4-12)
    vs-record       recorder (McapSink.write of both images, the frame joint state and the command, as vs-record's
                    default records them)

Each stage is timed with its thread's CPU time (time.thread_time_ns: less sensitive to other processes on a
loaded machine than wall time) and the fractions of the frame's total are reported; cProfile over the same
loop (odd frames only; the even ones are timed) splits the recogniser (fitness vs the rest of the GA, MFF)
and gives PyBullet's getCameraImage. DDS transport between processes, the executor and the rclpy callbacks
are not in this in-process budget.

    .venv/bin/python benchmarks/bench_budget.py                 # -> benchmarks/results/budget.json
    .venv/bin/python benchmarks/bench_budget.py --write-docs    # also the table in docs/performance.md
    .venv/bin/python benchmarks/bench_budget.py --docs-only     # the table from the existing JSON
"""

from __future__ import annotations

import argparse
import cProfile
import json
import pstats
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from vs_interfaces.provenance import replace_block

ROOT = Path(__file__).resolve().parents[1]
RESULT = ROOT / "benchmarks" / "results" / "budget.json"
#: the same budget measured before the floor was painted and the render cropped (session 3: the tiled floor,
#: the whole image drawn); budget_box_floor.json is the one before that (the GEOM_BOX floor)
BEFORE = ROOT / "benchmarks" / "results" / "budget_tiled_floor.json"
DOC = ROOT / "docs" / "performance.md"
BLOCK = "bench_budget"  # <!-- bench_budget:begin --> ... :end -->

STAGES = [
    ("vs-sim", "physics"),
    ("vs-sim", "render"),
    ("vs-sim", "images to CDR"),
    ("vs-recognition", "receive (CDR + conversion)"),
    ("vs-recognition", "GA"),
    ("vs-recognition", "MFF"),
    ("vs-servo", "servo"),
    ("vs-record", "recorder"),
]


def measure(frames: int, width: int, height: int, population: int) -> dict:
    from rclpy.serialization import serialize_message

    from vs_interfaces import cdr
    from vs_interfaces.contract import JOINT_NAMES
    from vs_interfaces.conversions import arrays_to_joint_state, image_to_ndarray, ns_to_stamp
    from vs_interfaces.kinematics import ArmKinematics
    from vs_interfaces.mcap_core import McapSink
    from vs_interfaces.paper import E1_GOAL_C_PSI_M, E1_START_C_PSI_M
    from vs_interfaces.params import resolve
    from vs_recognition import mff as mff_core
    from vs_recognition.ga import GAConfig
    from vs_recognition.recogniser import Recogniser
    from vs_servo import params as SP
    from vs_servo.control import ServoController, ServoParams
    from vs_servo.goals import ConstantGoal
    from vs_sim.core import SimConfig, Simulator, marker_pose_from_start

    sim = Simulator(SimConfig(clock_mode="lockstep", width=width, height=height))
    kin = ArmKinematics()
    rec = Recogniser(sim.rig, GAConfig(population=population, seed=0))
    values = resolve(SP.SPECS, {})
    ctrl = ServoController(ServoParams.from_values(values, kin.lower, kin.upper, kin.velocity_limits), kin.w_J_c)
    goal = ConstantGoal(E1_GOAL_C_PSI_M)
    tmp = tempfile.TemporaryDirectory()
    sink = McapSink(Path(tmp.name) / "budget.mcap")
    sink.add_channel("/frame_joint_states", "sensor_msgs/msg/JointState")
    sink.add_channel("/stereo/left/image_raw", "sensor_msgs/msg/Image")
    sink.add_channel("/stereo/right/image_raw", "sensor_msgs/msg/Image")
    sink.add_channel("/joint_command", "sensor_msgs/msg/JointState")
    cpu = {s: [] for _, s in STAGES}
    wall_total = []
    prof = cProfile.Profile()
    try:
        sim.set_marker_pose(marker_pose_from_start(E1_START_C_PSI_M))
        q_dot_d = np.zeros(7)
        prev = None
        tick = time.thread_time_ns
        for k in range(frames):
            w0 = time.perf_counter()
            profiled = k % 2 == 1  # odd frames under cProfile (its overhead), even frames timed
            if profiled:
                prof.enable()
            t0 = tick()
            sim.submit_command(sim.time_ns(), list(JOINT_NAMES), q_dot_d)
            sim.advance_to_next_frame()
            t1 = tick()
            frame = sim.render_frame()
            t2 = tick()
            stamp = ns_to_stamp(frame.stamp_ns)
            wire = [
                cdr.image(stamp.sec, stamp.nanosec, side, img) for side, img in (("l", frame.left), ("r", frame.right))
            ]
            t3 = tick()
            left, right = (image_to_ndarray(cdr.image_view(b)) for b in wire)
            t5 = tick()
            q, q_dot = frame.joints.q, frame.joints.q_dot
            motion = None
            if prev is not None:
                motion = mff_core.Motion(kin.w_T_c(q).rotation, kin.w_J_c(q), q_dot, (frame.stamp_ns - prev) * 1e-9)
            t6 = tick()
            est = rec.step(left, right, motion, stamp_s=frame.stamp_ns * 1e-9, w_T_c=kin.w_T_c(q))
            t7 = tick()
            w_T_c = kin.w_T_c(q)
            result = ctrl.step(
                est.c_T_m,
                frame.stamp_ns * 1e-9,
                goal.sample(frame.stamp_ns * 1e-9),
                q,
                w_T_c.rotation,
                kin.w_J_c(q),
                valid=est.valid,
                fitness=est.fitness,
            )
            q_dot_d = np.asarray(result.q_dot_d, dtype=float)
            t8 = tick()
            for topic, js in (
                ("/frame_joint_states", arrays_to_joint_state(stamp, position=q, velocity=q_dot)),
                ("/joint_command", arrays_to_joint_state(stamp, velocity=q_dot_d)),
            ):
                sink.write(topic, serialize_message(js), frame.stamp_ns, frame.stamp_ns)
            for topic, b in zip(("/stereo/left/image_raw", "/stereo/right/image_raw"), wire):
                sink.write(topic, b, frame.stamp_ns, frame.stamp_ns)
            t9 = tick()
            prev = frame.stamp_ns
            if profiled:
                prof.disable()
                continue
            wall_total.append(time.perf_counter() - w0)
            if k == 0:  # warm-up frame (first render, GA search from scratch): not counted
                continue
            for name, dt in zip(
                [s for _, s in STAGES if s != "MFF" and s != "GA"] + ["motion", "rec"],
                [t1 - t0, t2 - t1, t3 - t2, t5 - t3, t8 - t7, t9 - t8, t6 - t5, t7 - t6],
            ):
                cpu.setdefault(name, []).append(dt)
    finally:
        sink.close()
        tmp.cleanup()
        sim.close()
    st = pstats.Stats(prof)

    def cum(fn_name: str, file_part: str) -> float:
        return sum(v[3] for (f, _, n), v in st.stats.items() if n == fn_name and file_part in f)

    mff_s = cum("shift", "vs_recognition/mff.py")
    rec_s = cum("step", "vs_recognition/recogniser.py")
    fit_s = cum("evaluate", "vs_recognition/fitness.py")
    gl_s = sum(v[3] for (f, _, n), v in st.stats.items() if "getCameraImage" in n)
    render_prof = cum("render_frame", "vs_sim/core.py")
    # MFF = building Motion (FK + Jacobian of the frame) + the population shift; GA = the rest of the step
    mff_frac = mff_s / rec_s if rec_s > 0 else 0.0
    rec_cpu = np.asarray(cpu.pop("rec"), dtype=float)
    motion_cpu = np.asarray(cpu.pop("motion"), dtype=float)
    cpu["MFF"] = list(rec_cpu * mff_frac + motion_cpu)
    cpu["GA"] = list(rec_cpu * (1.0 - mff_frac))
    means = {s: float(np.mean(cpu[s])) for _, s in STAGES}
    total = sum(means.values())
    rows = [
        {"node": node, "stage": s, "fraction": means[s] / total, "cpu_ms_under_load": means[s] * 1e-6}
        for node, s in STAGES
    ]
    return {
        "frames_counted": len(wall_total) - 1,
        "frames_profiled": frames // 2,
        "width": width,
        "height": height,
        "population": population,
        "stages": rows,
        "total_cpu_ms_under_load": total * 1e-6,
        "wall_ms_per_frame_under_load_median": float(np.median(wall_total[1:]) * 1e3),
        "profile": {
            "getCameraImage_fraction_of_render": gl_s / render_prof if render_prof > 0 else None,
            "fitness_fraction_of_recogniser_step": fit_s / rec_s if rec_s > 0 else None,
            "mff_shift_fraction_of_recogniser_step": mff_frac,
        },
        "note": "fractions of the in-process CPU time of one frame (thread CPU time); the machine was loaded, "
        "so absolute ms are not figures of this machine's speed",
    }


def table(doc: dict, before: dict | None = None) -> str:
    f, pv = doc["figures"], doc["provenance"]
    load = pv.get("load", {})
    lines = [
        f"Per-stage budget of one frame (`.venv/bin/python benchmarks/bench_budget.py --write-docs`, "
        f"benchmarks/results/budget.json: commit {pv.get('git_commit', '?')[:10]}, {pv.get('date', '?')}, "
        f"load average during the run: mean {load.get('during_mean', '?')}, max {load.get('during_max', '?')}; "
        f"{f['width']}x{f['height']}, population "
        f"{f['population']}, {f['frames_counted']} E1 frames in lockstep, in-process, thread CPU time). "
        "Fractions only: the machine was loaded.",
        "",
    ]
    prev = {}
    if before is not None:
        prev = {r["stage"]: r["fraction"] for r in before["figures"]["stages"]}
        bp = before["provenance"]
        lines[0] += (
            f" Before: the tiled floor, the whole image drawn, {before['provenance'].get('command', '')!s} at commit "
            f"{bp.get('git_commit', '?')[:10]} (benchmarks/results/budget_tiled_floor.json, load mean "
            f"{bp.get('load', {}).get('during_mean', '?')}); ms under different loads: compare the fractions."
        )
        prev_ms = {r["stage"]: r["cpu_ms_under_load"] for r in before["figures"]["stages"]}
        lines += [
            "| node | stage | fraction of the frame | ms CPU (under load) | before: fraction | before: ms |",
            "|---|---|---|---|---|---|",
        ]
    else:
        lines += ["| node | stage | fraction of the frame | ms CPU (under load) |", "|---|---|---|---|"]
    for r in f["stages"]:
        row = f"| {r['node']} | {r['stage']} | {100 * r['fraction']:.1f} % | {r['cpu_ms_under_load']:.2f} |"
        if before is not None:
            s_ = r["stage"]
            row += f" {100 * prev[s_]:.1f} % | {prev_ms[s_]:.2f} |" if s_ in prev else " | |"
        lines.append(row)
    p = f["profile"]
    lines += [
        "",
        f"cProfile: PyBullet getCameraImage is {100 * p['getCameraImage_fraction_of_render']:.0f} % of "
        f"render; the fitness is {100 * p['fitness_fraction_of_recogniser_step']:.0f} % of the recogniser "
        f"step. Not in this budget: DDS transport between processes, executors, rclpy callbacks.",
    ]
    return "\n".join(lines)


def write_docs(doc: dict) -> None:
    before = json.loads(BEFORE.read_text()) if BEFORE.exists() else None
    replace_block(DOC, BLOCK, table(doc, before), missing="append")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--frames", type=int, default=150)
    ap.add_argument("--width", type=int, default=320)
    ap.add_argument("--height", type=int, default=240)
    ap.add_argument("--population", type=int, default=100)
    ap.add_argument("--out", type=Path, default=RESULT)
    ap.add_argument("--write-docs", action="store_true")
    ap.add_argument("--docs-only", action="store_true", help="regenerate the docs table from --out")
    a = ap.parse_args(argv)
    if not a.docs_only:
        from vs_interfaces.provenance import LoadSampler, write_result

        with LoadSampler() as load:
            figures = measure(a.frames, a.width, a.height, a.population)
        write_result(a.out, figures, load=load, command=sys.argv)
    doc = json.loads(a.out.read_text())
    print(table(doc))
    if a.write_docs or a.docs_only:
        write_docs(doc)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
