"""Benchmark of the feed-forward modes (issue #14): real lockstep graph runs through ``vs-run``.

Combinations (recogniser ``mff`` / servo ``feedforward``): off/none, hand/none (the paper), hand/goal,
hand_target/goal_target, off/goal_target (a ViSP-style "estimate the target's velocity and feed it to the
controller" baseline without MFF). Cases:

* ``e2_T20``, ``e2_T40``, ``e2_T60``  E2 (Eq. 19) at T = 20 / 40 / 60 s, still target
* ``e3``      E3, the robot turning θ = 8° sin(2πτ/40 s) (Eq. 21), started after 5 s (not 10 s, to save time)
* ``line``    the robot driving back and forth along x_R (vs-mobile-target ``line``, 0.2 m towards the arm
              and back at 0.05 m/s), started after 5 s
* ``still``   E1 (step to the goal, still target) for 60 s: settling, and the hand jitter after settling

Figures per run, over the case's window (whole half-periods of the motion after the start transient, so the
RMS of a sinusoidal error equals its RMS over whole periods): the RMS per component of ᴱ⁰Δψ (Eq. 16-18), the
tracking lag (cross-correlation of desired and actual hand pose), F̄ (Eq. 14, whole run), the target-twist
estimate's error against ground truth; ``still``: settling times and the jitter (RMS of ᴱ⁰Δψ after 30 s).
Lockstep: the results do not depend on the machine's load (only the wall time does).

    python benchmarks/bench_feedforward.py run [--cases e2_T20 e3 ...] [--combos hand/none ...] [--seeds 1 2 3]
                                              [--jobs 2] [--runs DIR]
    python benchmarks/bench_feedforward.py report [--runs DIR [DIR ...]] [--remeasure] [--write-docs]
    python benchmarks/bench_feedforward.py replay [--runs DIR]   # the target filter's noise parameters, offline

``run`` keeps each run's MCAP and a ``metrics.json`` in ``--runs`` (default /tmp/vs_bench_feedforward) and
skips runs whose metrics exist, so a subset (``--cases``/``--combos``/``--seeds``, run seed by seed) can be run now
and the rest later into the same directory; ``report`` merges every metrics file of one or more ``--runs``
directories into
``benchmarks/results/bench_feedforward.json`` (mean ± std over seeds, with provenance) and, with
``--write-docs``, rewrites the generated tables in docs/BEYOND_THE_PAPER.md, vs_servo/README.md,
vs_recognition/README.md.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from vs_analysis.history import load_recording  # noqa: E402
from vs_analysis.metrics import COMPONENTS, hand_pose_error, rms, settling_time, target_twist_error, tracking_lag  # noqa: E402
from vs_interfaces.provenance import DocsBlockError, LoadSampler, loadavg, replace_block, write_result  # noqa: E402

RESULT = ROOT / "benchmarks" / "results" / "bench_feedforward.json"
COMBOS = ("off/none", "hand/none", "hand/goal", "hand_target/goal_target", "off/goal_target")
PAPER_COMBO = "hand/none"
SETTLE_S = 6.0  # start transient left out of the E2 windows (GA convergence from its random start)


def _e2(T: float) -> dict:
    w0 = SETTLE_S
    w1 = w0 + T / 2.0
    return {
        "scenario": "e2_dynamic",
        "window": [w0, w1],
        "sets": [f"nodes.servo.params.sinusoid_period={T}", f"goal.period={T}", f"duration={w1 + 0.5}"],
    }


CASES: dict[str, dict] = {
    "e2_T20": _e2(20.0),
    "e2_T40": _e2(40.0),
    "e2_T60": _e2(60.0),
    # the robot starts turning at 5 s; window = the first half period of the turn
    "e3": {
        "scenario": "e3_moving_target",
        "window": [5.0, 25.0],
        "sets": ["nodes.mobile.params.start_delay=5.0", "duration=25.5"],
    },
    # backwards (towards the arm) 0.2 m and back at 0.05 m/s (the farther side is out of the arm's reach)
    "line": {
        "scenario": "e3_moving_target",
        "window": [5.0, 15.0],
        "sets": [
            "nodes.mobile.params.profile=line",
            "nodes.mobile.params.start_delay=5.0",
            "nodes.mobile.params.line_distance=-0.2",
            "nodes.mobile.params.line_speed=0.05",
            "duration=15.5",
        ],
    },
    "still": {"scenario": "e1_step", "window": [30.0, 60.0], "sets": ["duration=60.0"]},
}


def run_dir(runs: Path, case: str, combo: str, seed: int) -> Path:
    return runs / f"{case}-{combo.replace('/', '-')}-seed{seed}"


def vs_run_command(case: str, combo: str, seed: int, out: Path) -> list[str]:
    mff, ff = combo.split("/")
    c = CASES[case]
    cmd = [
        str(Path(sys.executable).parent / "vs-run"),
        c["scenario"],
        "--mff",
        mff,
        "--feedforward",
        ff,
        "--set",
        f"seed={seed}",
        "--out",
        str(out),
        "--quiet",
    ]
    for s in c["sets"]:
        cmd += ["--set", s]
    return cmd


def lag_fit(
    t: np.ndarray, desired: np.ndarray, actual: np.ndarray, sel: np.ndarray, max_lag: float = 2.5, step: float = 0.005
) -> float | None:
    """The delay L [s] that best explains the actual hand pose as the desired one delayed, a(t) ≈ d(t − L), by
    least squares over the window ``sel`` (d interpolated over the whole run, so the window is not cut short;
    a plain cross-correlation over a half period is biased towards L = 0). None if d does not move."""
    if np.ptp(desired[sel]) < 1e-6:
        return None
    best, best_L = np.inf, None
    for L in np.arange(0.0, max_lag + 1e-12, step):
        ts = t[sel] - L
        ok = ts >= t[0]
        if ok.sum() < 10:
            break
        e = np.mean((actual[sel][ok] - np.interp(ts[ok], t, desired)) ** 2)
        if e < best:
            best, best_L = e, float(L)
    return best_L


def estimate_error(h, sel_t: tuple[float, float]) -> dict:
    """The recogniser's ʷT̂_M = ʷT_C ᶜT̂_M against the true marker (both from ground truth hand poses, evaluation
    only) over the window: bias and std per axis (mm, mrad) -- the measurement noise the target filter sees."""
    from vs_interfaces.contract import TOPICS

    s_e, est, _fit, valid = h.estimates()
    s_c, w_T_c = h.poses(TOPICS.gt_w_T_c)
    s_m, w_T_m = h.poses(TOPICS.gt_w_T_m)
    ic, im = {int(s): i for i, s in enumerate(s_c)}, {int(s): i for i, s in enumerate(s_m)}
    P, R = [], []
    import pinocchio as pin

    for i, s in enumerate(s_e):
        t = (int(s) - int(s_e[0])) * 1e-9
        if not (sel_t[0] <= t <= sel_t[1]) or not valid[i] or int(s) not in ic or int(s) not in im:
            continue
        w = w_T_c[ic[int(s)]] * est[i]
        m = w_T_m[im[int(s)]]
        P.append(w.translation - m.translation)
        R.append(pin.log3(w.rotation @ m.rotation.T))
    if len(P) < 3:
        return {}
    P, R = 1000 * np.array(P), 1000 * np.array(R)
    return {
        "frames": len(P),
        "position_bias_mm": P.mean(0).tolist(),
        "position_std_mm": P.std(0).tolist(),
        "rotation_bias_mrad": R.mean(0).tolist(),
        "rotation_std_mrad": R.std(0).tolist(),
    }


def measure(mcap: Path, case: str) -> dict:
    """The figures of one run from its MCAP."""
    h = load_recording(mcap)
    he = hand_pose_error(h)
    t, dpsi, psi_d, psi_a = he.t, he.e0_dpsi, he.e0_psi_d, he.e0_psi
    t = t - t[0]
    w0, w1 = CASES[case]["window"]
    sel = (t >= w0) & (t <= w1)
    out: dict = {"window_s": [w0, w1], "frames_in_window": int(sel.sum())}
    r = rms(dpsi[sel])
    out["rms"] = {c: float(r[i] * (1000 if i < 3 else 1)) for i, c in enumerate(COMPONENTS)}  # mm, ε
    out["lag_xcorr_s"] = tracking_lag(t[sel], psi_d[sel], psi_a[sel])
    out["lag_s"] = {c: lag_fit(t, psi_d[:, i], psi_a[:, i], sel) for i, c in enumerate(COMPONENTS)}
    amp = np.ptp(psi_d[sel], axis=0)
    out["moving_component"] = COMPONENTS[int(np.argmax(amp[:3]))] if sel.any() else None
    out["estimate_error"] = estimate_error(h, (w0, w1))
    st = h.stream("/recognition/pose_estimate")
    fit = np.array([m.fitness for m in st.msgs])
    out["fitness_mean"] = float(np.mean(fit))  # Eq. (14), whole run
    out["invalid_fraction"] = float(np.mean([not m.valid for m in st.msgs]))
    out["mff_target_applied_fraction"] = float(
        np.mean([bool(getattr(m, "mff_target_applied", False)) for m in st.msgs])
    )
    out["target_twist"] = target_twist_error(h)
    if case == "still":
        p = settling_time(t, dpsi[:, :3], [0.005] * 3)
        o = settling_time(t, dpsi[:, 3:], [0.005] * 3)
        out["settling_s"] = {"position": p, "orientation": o}
        # the same band about the run's own steady state (the mean over the jitter window) instead of zero: the
        # loop's settling without the recogniser's constant bias (a rotation bias of a few mrad puts the hand
        # several mm off at the marker's distance, and then the band about zero is never entered)
        ss = dpsi[sel].mean(axis=0)
        out["settling_steady_s"] = {
            "position": settling_time(t, dpsi[:, :3] - ss[:3], [0.005] * 3),
            "orientation": settling_time(t, dpsi[:, 3:] - ss[3:], [0.005] * 3),
        }
        out["steady_offset"] = {"position_mm": (1000 * ss[:3]).tolist(), "orientation": ss[3:].tolist()}
        # jitter: the fluctuation about the mean (the recognition's constant bias is not jitter); and the RMS
        out["jitter_mm"] = float(1000 * np.sqrt(np.sum(np.var(dpsi[sel, :3], axis=0))))
        out["jitter_eps"] = float(np.sqrt(np.sum(np.var(dpsi[sel, 3:], axis=0))))
        out["rms_settled_mm"] = float(1000 * np.sqrt(np.mean(np.sum(dpsi[sel, :3] ** 2, axis=1))))
        # the joint-velocity command's activity after settling (a runaway shows here first)
        cmd = h.stream("/arm/joint_velocity_command")
        tc = (cmd.stamps - cmd.stamps[0]) * 1e-9
        qd = np.array([m.velocity for m in cmd.msgs])[(tc >= w0) & (tc <= w1)]
        out["q_dot_d_rms"] = float(np.sqrt(np.mean(np.sum(qd**2, axis=1)))) if len(qd) else None
    out["run"] = {k: h.run_info.get(k) for k in ("scenario", "mff", "seed", "git_commit", "command")}
    return out


def one(runs: Path, case: str, combo: str, seed: int) -> dict | None:
    out = run_dir(runs, case, combo, seed)
    mfile = out / "metrics.json"
    if mfile.exists():
        return json.loads(mfile.read_text())
    out.mkdir(parents=True, exist_ok=True)
    cmd = vs_run_command(case, combo, seed, out)
    t0, load0 = time.time(), loadavg()
    with open(out / "bench.log", "w") as log:
        code = subprocess.run(cmd, stdout=log, stderr=subprocess.STDOUT, cwd=ROOT).returncode
    wall = time.time() - t0
    if code != 0 or not (out / "run.mcap").exists():
        print(f"[bench_feedforward] {case} {combo} seed {seed}: vs-run exit {code}, see {out}/bench.log", flush=True)
        return None
    m = measure(out / "run.mcap", case)
    m.update(case=case, combo=combo, seed=seed, wall_s=round(wall, 1), load_before=load0, load_after=loadavg())
    mfile.write_text(json.dumps(m, indent=1, default=float))
    r = m["rms"]
    print(
        f"[bench_feedforward] {case} {combo} seed {seed}: x {r['x']:.2f} y {r['y']:.2f} z {r['z']:.2f} mm, "
        f"lag {m['lag_s']}, F̄ {m['fitness_mean']:.4f}, wall {wall:.0f} s",
        flush=True,
    )
    return m


def metric_files(runs: list[Path]) -> list[Path]:
    """Every run's metrics.json in the run directories (merged: a later directory's run replaces an earlier one's
    of the same case, combo and seed)."""
    by_name: dict[str, Path] = {}
    for d in runs:
        for mfile in sorted(d.glob("*/metrics.json")):
            by_name[mfile.parent.name] = mfile
    return [by_name[k] for k in sorted(by_name)]


def cmd_remeasure(runs: list[Path]) -> None:
    """Recompute every run's figures from its kept MCAP with this file's ``measure`` (same runs, new figures)."""
    for mfile in metric_files(runs):
        old = json.loads(mfile.read_text())
        m = measure(mfile.parent / "run.mcap", old["case"])
        for k in ("case", "combo", "seed", "wall_s", "load_before", "load_after"):
            m[k] = old[k]
        mfile.write_text(json.dumps(m, indent=1, default=float))


def cmd_run(a) -> int:
    # seed by seed: a batch cut short leaves every case and combo with the same seeds
    jobs = [(c, k, s) for s in a.seeds for c in a.cases for k in a.combos]
    with ThreadPoolExecutor(max_workers=a.jobs) as ex:
        list(ex.map(lambda j: one(a.runs, *j), jobs))
    return 0


# --- replay: the target filter's parameters, offline over recorded estimates ---------------------------------
REPLAY_RESULT = ROOT / "benchmarks" / "results" / "target_filter_replay.json"
REPLAY_WINDOWS = {"still": (10.0, 60.0), "e2_T20": (8.0, 16.0), "e3": (5.0, 25.0), "line": (5.0, 15.0)}
#: (name, filter overrides): session 2's defaults; σ from the measured scatter with the same velocity bandwidth
#: (q scaled by σ², the same Kalman gains); then smaller q; each without and with the twist shrinkage
REPLAY_CONFIGS = (
    (
        "session 2: σ 3 mm / 10 mrad, q 1e-4 / 1e-3",
        dict(sigma_position=0.003, sigma_rotation=0.01, q_linear=1e-4, q_angular=1e-3),
    ),
    ("σ 1 mm / 2.5 mrad, same bandwidth (q 1.1e-5 / 6.25e-5)", dict(q_linear=1.111e-5, q_angular=6.25e-5)),
    ("σ 1 mm / 2.5 mrad, q / 3", dict(q_linear=3.7e-6, q_angular=2.08e-5)),
    ("σ 1 mm / 2.5 mrad, q / 10 (the defaults)", dict()),
)


def replay_measurements(mcap: Path) -> list[tuple[float, object, np.ndarray]]:
    """(t [s], ʷT̂_M or None when invalid, true twist) per estimate of a recording. ʷT_C from ground truth (the
    pose FK gives for the frame joint state; evaluation only: this is an offline calibration)."""
    from vs_analysis.metrics import true_marker_twist
    from vs_interfaces.contract import TOPICS

    h = load_recording(mcap)
    s_e, est, _fit, valid = h.estimates()
    s_c, w_T_c = h.poses(TOPICS.gt_w_T_c)
    ic = {int(s): i for i, s in enumerate(s_c)}
    s_t, truth = true_marker_twist(h)
    it = {int(s): i for i, s in enumerate(s_t)}
    rows = []
    for i, s in enumerate(s_e):
        j, k = ic.get(int(s)), it.get(int(s))
        w = w_T_c[j] * est[i] if (j is not None and valid[i]) else None
        rows.append(((int(s) - int(s_e[0])) * 1e-9, w, truth[k] if k is not None else np.full(6, np.nan)))
    return rows


def replay_one(rows, config, window) -> dict:
    from vs_recognition.target_motion import TargetMotionFilter

    f = TargetMotionFilter(config)
    raw, fed, tru, d2, conv, nees = [], [], [], [], [], []
    for t, w_T_m, truth in rows:
        if w_T_m is not None:
            f.update(t, w_T_m)
        else:
            f.miss(t)
        e = f.estimate()
        if not (window[0] <= t <= window[1]):
            continue
        conv.append(e is not None and e.converged)
        if e is None or not e.converged or not np.all(np.isfinite(truth)):
            continue
        raw.append(e.raw), fed.append(e.twist), tru.append(truth), d2.append(e.significance)
        err = e.raw - truth
        P = e.covariance
        nees.append([err[:3] @ np.linalg.solve(P[:3, :3], err[:3]), err[3:] @ np.linalg.solve(P[3:, 3:], err[3:])])
    raw, fed, tru, d2, nees = map(np.array, (raw, fed, tru, d2, nees))

    def r(a):  # RMS of the norm, mm/s and mrad/s
        return [float(1000 * np.sqrt(np.mean(np.sum(a[:, p] ** 2, axis=1)))) for p in (slice(0, 3), slice(3, 6))]

    return {
        "converged_fraction": float(np.mean(conv)),
        "resets": f.resets,
        "rejected": f.rejected,
        "true_rms": r(tru),
        "raw_error_rms": r(raw - tru),
        "fed_error_rms": r(fed - tru),
        "fed_rms": r(fed),
        "nees_mean": nees.mean(axis=0).tolist(),
        "significance_median": np.median(d2, axis=0).tolist(),
        "significance_p99": np.percentile(d2, 99, axis=0).tolist(),
    }


def cmd_replay(runs: Path) -> int:
    """Replay the target-motion filter over the recorded estimates of every ``hand/none`` run in ``runs`` (the
    recogniser's estimates do not depend on the filter there) for each of REPLAY_CONFIGS."""
    from dataclasses import replace

    from vs_recognition.target_motion import TargetMotionConfig

    data = {}
    for case in REPLAY_WINDOWS:
        for seed in (1, 2, 3):
            d = run_dir(runs, case, PAPER_COMBO, seed)
            if (d / "metrics.json").exists():
                data[(case, seed)] = replay_measurements(d / "run.mcap")
    if not data:
        print(f"[bench_feedforward] replay: no {PAPER_COMBO} runs in {runs}", flush=True)
        return 1
    commits = sorted(
        {
            str(json.loads((run_dir(runs, c, PAPER_COMBO, s) / "metrics.json").read_text())["run"].get("git_commit"))
            for c, s in data
        }
    )
    out: dict = {
        "runs": sorted(f"{c} seed {s}" for c, s in data),
        "runs_dir": str(runs),
        "runs_git_commit": commits,
        "windows_s": REPLAY_WINDOWS,
        "configs": {},
    }
    for name, over in REPLAY_CONFIGS:
        for k in (0.0, 3.0):
            cfg = replace(TargetMotionConfig(), twist_shrinkage=k, **over)
            per_case = {}
            for case in REPLAY_WINDOWS:
                res = [replay_one(rows, cfg, REPLAY_WINDOWS[case]) for (c, _s), rows in data.items() if c == case]
                if res:
                    per_case[case] = {
                        key: np.mean([x[key] for x in res], axis=0).tolist() for key in res[0] if key != "resets"
                    } | {"resets": int(sum(x["resets"] for x in res)), "seeds": len(res)}
            out["configs"][f"{name}, shrinkage k={k:g}"] = {"overrides": over | {"twist_shrinkage": k}, **per_case}
    write_result(REPLAY_RESULT, out, command=sys.argv)
    for name, c in out["configs"].items():
        print(name)
        for case in REPLAY_WINDOWS:
            if case in c:
                x = c[case]
                print(
                    f"  {case:7s} fed RMS {x['fed_rms'][0]:.2f} mm/s {x['fed_rms'][1]:.2f} mrad/s | fed error "
                    f"{x['fed_error_rms'][0]:.2f} / {x['fed_error_rms'][1]:.2f} (raw {x['raw_error_rms'][0]:.2f} / "
                    f"{x['raw_error_rms'][1]:.2f}, true {x['true_rms'][0]:.2f} / {x['true_rms'][1]:.2f}) | NEES "
                    f"{x['nees_mean'][0]:.2f} / {x['nees_mean'][1]:.2f} | converged {x['converged_fraction']:.3f}, "
                    f"resets {x['resets']}",
                    flush=True,
                )
    return 0


# --- report ------------------------------------------------------------------------------------------------
def _ms(values) -> dict | None:
    v = np.array([x for x in values if x is not None], float)
    if v.size == 0:
        return None
    return {"mean": float(v.mean()), "std": float(v.std(ddof=1)) if v.size > 1 else 0.0, "n": int(v.size)}


def aggregate(runs: list[Path]) -> dict:
    rows = [json.loads(p.read_text()) for p in metric_files(runs)]
    out: dict = {
        "cases": {k: {"scenario": v["scenario"], "window_s": v["window"], "sets": v["sets"]} for k, v in CASES.items()},
        "combos": list(COMBOS),
        "runs": rows,
        "summary": {},
    }
    for case in CASES:
        for combo in COMBOS:
            sel = [r for r in rows if r["case"] == case and r["combo"] == combo]
            if not sel:
                continue
            moving = sel[0]["moving_component"]
            s = {
                "seeds": sorted(r["seed"] for r in sel),
                "rms": {c: _ms(r["rms"][c] for r in sel) for c in COMPONENTS},
                "fitness_mean": _ms(r["fitness_mean"] for r in sel),
                "lag_component": moving,
                "lag_s": _ms(r["lag_s"].get(moving) for r in sel),
                "twist_valid_fraction": _ms(r["target_twist"].get("valid_fraction") for r in sel),
                "twist_linear_error_median_mm_s": _ms(
                    r["target_twist"].get("linear_error_mm_s", {}).get("median") for r in sel
                ),
                "twist_angular_error_median_mrad_s": _ms(
                    r["target_twist"].get("angular_error_mrad_s", {}).get("median") for r in sel
                ),
                "wall_s": _ms(r["wall_s"] for r in sel),
            }
            if case == "still":
                s["jitter_mm"] = _ms(r["jitter_mm"] for r in sel)
                s["jitter_eps"] = _ms(r["jitter_eps"] for r in sel)
                s["rms_settled_mm"] = _ms(r.get("rms_settled_mm") for r in sel)
                s["q_dot_d_rms"] = _ms(r.get("q_dot_d_rms") for r in sel)
                s["settling_position_s"] = _ms(r["settling_s"]["position"] for r in sel)
                s["settling_orientation_s"] = _ms(r["settling_s"]["orientation"] for r in sel)
                s["settled_fraction_position"] = float(np.mean([r["settling_s"]["position"] is not None for r in sel]))
                for part in ("position", "orientation"):
                    s[f"settling_steady_{part}_s"] = _ms(r.get("settling_steady_s", {}).get(part) for r in sel)
            out["summary"][f"{case}|{combo}"] = s
    out["acceptance"] = acceptance(out["summary"])
    return out


def acceptance(S: dict) -> dict:
    """Issue #14's acceptance targets, judged on the means (None: not measured)."""
    best, paper = "hand_target/goal_target", PAPER_COMBO

    def m(key, *path):
        v = S.get(key)
        for p in path:
            v = None if v is None else v.get(p)
        return None if v is None else v["mean"]

    out = {}
    x20 = m(f"e2_T20|{best}", "rms", "x")
    out["e2_T20_x_rms_le_5mm"] = {"value_mm": x20, "ok": None if x20 is None else x20 <= 5.0}
    lag, lag_off = m(f"e3|{best}", "lag_s"), m("e3|off/none", "lag_s")
    x3 = m(f"e3|{best}", "rms", "x")
    out["e3_lag_below_no_mff"] = {
        "value_s": lag,
        "no_mff_s": lag_off,
        "ok": None if lag is None or lag_off is None else lag < lag_off,
    }
    out["e3_x_rms_le_4mm"] = {"value_mm": x3, "ok": None if x3 is None else x3 <= 4.0}
    j, j0 = m(f"still|{best}", "jitter_mm"), m(f"still|{paper}", "jitter_mm")
    out["still_jitter_le_1.2x_paper"] = {
        "value_mm": j,
        "paper_mm": j0,
        "ratio": None if j is None or not j0 else j / j0,
        "ok": None if j is None or not j0 else j <= 1.2 * j0,
    }
    for kind in ("", "steady_"):  # the band about zero (the one settling definition), and about the steady state
        for part in ("position", "orientation"):
            key = f"settling_{kind}{part}_s"
            st, st0 = m(f"still|{best}", key), m(f"still|{paper}", key)
            # mean over seeds, compared within one standard deviation of the paper combo's seeds (a tie is no slower)
            sd0 = (S.get(f"still|{paper}", {}).get(key) or {}).get("std", 0.0)
            out[f"e1_{key[:-2]}_not_slower"] = {
                "value_s": st,
                "paper_s": st0,
                "paper_std_s": sd0 if st0 is not None else None,
                "ok": None if st is None or st0 is None else st <= st0 + sd0,
            }
            if st is None and st0 is None and f"still|{best}" in S and f"still|{paper}" in S:
                out[f"e1_{key[:-2]}_not_slower"]["note"] = "neither settles in any seed"
    return out


def _f(ms: dict | None, nd: int = 2) -> str:
    if not ms:
        return "—"
    return f"{ms['mean']:.{nd}f} ± {ms['std']:.{nd}f}" + ("" if ms["n"] >= 3 else f" (n={ms['n']})")


def worse_than_paper(S: dict) -> list[str]:
    """Every (case, combo, figure) where a mode is worse than the paper's combo beyond the seeds' scatter: the RMS
    per position component, the lag and, on the still target, the jitter and the settling to the steady state."""
    out = []
    for case in CASES:
        ref = S.get(f"{case}|{PAPER_COMBO}")
        if ref is None:
            continue
        for combo in COMBOS:
            s = S.get(f"{case}|{combo}")
            if combo == PAPER_COMBO or s is None:
                continue
            figs = [(f"{c} RMS", s["rms"][c], ref["rms"][c], "mm") for c in ("x", "y", "z")]
            figs.append(("lag", s["lag_s"], ref["lag_s"], "s"))
            if case == "still":
                figs += [
                    ("jitter", s["jitter_mm"], ref["jitter_mm"], "mm"),
                    (
                        "settling to steady state",
                        s.get("settling_steady_position_s"),
                        ref.get("settling_steady_position_s"),
                        "s",
                    ),
                ]
            for name, a, b, unit in figs:
                if a and b and a["mean"] > b["mean"] + a["std"] + b["std"]:
                    out.append(f"{case} {combo} {name} {a['mean']:.2f} vs {b['mean']:.2f} {unit}")
    return out


def _fig(name: str, value) -> str:
    return value if isinstance(value, str) else f"{name} {value:.3g}"


def table(doc: dict) -> str:
    from vs_interfaces.provenance import provenance_line

    S = doc["figures"]["summary"]
    lines = [
        "| case | mff / feedforward | x RMS [mm] | y RMS [mm] | z RMS [mm] | ε RMS (max of 3) | lag [s] | F̄ | "
        "twist error [mm/s, mrad/s] |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for case in CASES:
        for combo in COMBOS:
            s = S.get(f"{case}|{combo}")
            if s is None or case == "still":
                continue
            eps = max((s["rms"][c] for c in ("eps1", "eps2", "eps3")), key=lambda m: m["mean"])
            tw = (
                "—"
                if not s["twist_linear_error_median_mm_s"]
                else f"{s['twist_linear_error_median_mm_s']['mean']:.1f}, "
                f"{s['twist_angular_error_median_mrad_s']['mean']:.1f}"
            )
            paper = " (paper)" if combo == PAPER_COMBO else ""
            lines.append(
                f"| {case} | {combo}{paper} | {_f(s['rms']['x'])} | {_f(s['rms']['y'])} | "
                f"{_f(s['rms']['z'])} | {_f(eps, 4)} | {_f(s['lag_s'])} ({s['lag_component']}) | "
                f"{_f(s['fitness_mean'], 4)} | {tw} |"
            )
    still = [(c, S[f"still|{c}"]) for c in COMBOS if f"still|{c}" in S]
    if still:
        lines += [
            "",
            "| still target (E1, 60 s) | hand jitter after 30 s [mm] (std) | jitter / paper's | RMS after 30 s [mm] | "
            "jitter ε | RMS q̇_d [rad/s] | settling position [s] | settling orientation [s] | "
            "settling to steady state, position / orientation [s] |",
            "|---|---|---|---|---|---|---|---|---|",
        ]
        j0 = (S.get(f"still|{PAPER_COMBO}") or {}).get("jitter_mm")
        for c, s in still:
            ratio = "—" if not j0 or not s["jitter_mm"] else f"{s['jitter_mm']['mean'] / j0['mean']:.2f}"
            sp = _f(s["settling_position_s"])
            frac = s.get("settled_fraction_position")
            if frac is not None and frac < 1.0:
                sp = f"never in {round((1 - frac) * len(s['seeds']))} of {len(s['seeds'])} seeds" + (
                    "" if sp == "—" else f"; else {sp}"
                )
            lines.append(
                f"| {c}{' (paper)' if c == PAPER_COMBO else ''} | {_f(s['jitter_mm'], 3)} | {ratio} | "
                f"{_f(s['rms_settled_mm'])} | {_f(s['jitter_eps'], 5)} | {_f(s['q_dot_d_rms'], 4)} | "
                f"{sp} | {_f(s['settling_orientation_s'])} | {_f(s.get('settling_steady_position_s'))} / "
                f"{_f(s.get('settling_steady_orientation_s'))} |"
            )
        lines += [
            "",
            "Settling: the first time after which every component stays within 5 mm / 0.005 of zero (the analysis' "
            "one definition) and, last column, of the run's own steady state (its mean over 30–60 s): the loop's "
            "settling without the recogniser's constant bias, which can keep the hand a few mm off (a rotation "
            "bias of a few mrad at the marker's distance) so that the band about zero is never entered.",
        ]
    noise = [r["estimate_error"] for r in doc["figures"]["runs"] if r.get("estimate_error")]
    if noise:
        ps = np.median([n["position_std_mm"] for n in noise], axis=0)
        rs = np.median([n["rotation_std_mrad"] for n in noise], axis=0)
        lines += [
            "",
            f"Measurement noise the target filter sees (std of ʷT̂_M = ʷT_C ᶜT̂_M against the true marker pose "
            f"over each window, median over {len(noise)} runs; Σ_W, x_W is the optical axis): position "
            f"{ps[0]:.2f} / {ps[1]:.2f} / {ps[2]:.2f} mm, rotation {rs[0]:.1f} / {rs[1]:.1f} / {rs[2]:.1f} mrad "
            f"(x / y / z).",
        ]
    worse = worse_than_paper(S)
    if worse:
        lines += [
            "",
            "Worse than the paper's hand/none (mean higher by more than the two std combined): "
            + "; ".join(worse)
            + ".",
        ]
    acc = doc["figures"].get("acceptance", {})
    if acc:
        lines += [
            "",
            "Acceptance (issue #14, hand_target/goal_target, means): "
            + "; ".join(
                f"{k} {'✔' if v['ok'] else ('✘' if v['ok'] is False else 'not measured')} "
                f"({', '.join(_fig(a, b) for a, b in v.items() if a != 'ok' and b is not None)})"
                for k, v in acc.items()
            ),
        ]
    seeds = sorted({r["seed"] for r in doc["figures"]["runs"]})
    commits = sorted({str(r["run"].get("git_commit"))[:10] for r in doc["figures"]["runs"]})
    if "e3|hand/goal" in S:
        lines += [
            "",
            "E3's goal is constant, so there `goal` adds nothing and `hand/goal` repeats `hand/none` exactly "
            "(lockstep: the same seed gives the same run).",
        ]
    measured = {r["case"] for r in doc["figures"]["runs"]}
    missing = [k for k in CASES if k not in measured]
    lines += [
        "",
        f"Mean ± std over seeds {seeds} (n < 3 marked); windows per case: "
        + "; ".join(f"{k} {v['window_s']} s" for k, v in doc["figures"]["cases"].items() if k in measured)
        + (f"; not run in this batch (machine time): {', '.join(missing)}" if missing else "")
        + ". "
        f"Lockstep graph runs (`python benchmarks/bench_feedforward.py run`) at commit {', '.join(commits)}; "
        f"report: {provenance_line(doc)}. Generated from `benchmarks/results/bench_feedforward.json` by "
        "`python benchmarks/bench_feedforward.py report --write-docs`.",
    ]
    return "\n".join(lines)


BLOCK = "bench_feedforward"  # <!-- bench_feedforward:begin --> ... :end -->
DOCS = ("docs/BEYOND_THE_PAPER.md", "vs_servo/README.md", "vs_recognition/README.md")


def write_docs(doc: dict) -> None:
    text = table(doc)
    for rel in DOCS:
        try:
            replace_block(ROOT / rel, BLOCK, text)
        except DocsBlockError as e:
            print(f"[bench_feedforward] {e}, skipped", flush=True)
            continue
        print(f"[bench_feedforward] {rel}: table written", flush=True)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("run")
    r.add_argument("--cases", nargs="+", default=list(CASES), choices=list(CASES))
    r.add_argument("--combos", nargs="+", default=list(COMBOS), choices=list(COMBOS))
    r.add_argument("--seeds", nargs="+", type=int, default=[1, 2, 3])
    r.add_argument("--jobs", type=int, default=1)
    r.add_argument("--runs", type=Path, default=Path(os.environ.get("TMPDIR", "/tmp")) / "vs_bench_feedforward")
    rp = sub.add_parser("replay", help="the target filter's parameters, replayed over recorded hand/none runs")
    rp.add_argument("--runs", type=Path, default=Path(os.environ.get("TMPDIR", "/tmp")) / "vs_bench_feedforward")
    p = sub.add_parser("report")
    p.add_argument(
        "--runs",
        type=Path,
        nargs="+",
        default=[Path(os.environ.get("TMPDIR", "/tmp")) / "vs_bench_feedforward"],
        help="run directories to merge",
    )
    p.add_argument("--write-docs", action="store_true")
    p.add_argument("--remeasure", action="store_true", help="recompute the figures from the kept MCAPs first")
    a = ap.parse_args(argv)
    if a.cmd == "replay":
        return cmd_replay(a.runs)
    if a.cmd == "run":
        with LoadSampler() as load:
            code = cmd_run(a)
        (a.runs / f"load-{int(time.time())}.json").write_text(json.dumps(load.summary()))
        return code
    if a.remeasure:
        cmd_remeasure(a.runs)
    figures = aggregate(a.runs)
    loads = [json.loads(p.read_text()) for d in a.runs for p in sorted(d.glob("load-*.json"))]
    figures["run_batches_load"] = loads
    write_result(RESULT, figures, command=sys.argv)
    doc = json.loads(RESULT.read_text())
    if loads:  # the load while the runs ran, not while the report was written
        doc["provenance"]["load"] = {
            "during_mean": round(float(np.mean([x["during_mean"] for x in loads])), 2),
            "during_max": max(x["during_max"] for x in loads),
            "quiet": all(x["quiet"] for x in loads),
            "before": loads[0]["before"],
        }
        RESULT.write_text(json.dumps(doc, indent=2) + "\n")
    print(table(doc))
    if a.write_docs:
        write_docs(doc)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
