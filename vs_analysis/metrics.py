"""The experiment layer's metrics, one definition each (Sec. 4.2, Eq. 14-18): on a ``History`` (time × signals:
the kinematic loop's, the tuning's, or a recorded run's hand pose error) and on a ``Recording`` (a decoded MCAP).

Definitions (also in the README):

* F̄ (Eq. 14): the mean over all generations of the best fitness of each generation.
* Hand pose error ᴱ⁰Δψ (Eq. 16) = ᴱ⁰ψ_Ed − ᴱ⁰ψ_E: the desired hand pose ʷT_Cd = ʷT_M · ᶜᵈT_M⁻¹ (Eq. 4), from
  the *true* marker pose and the goal the servo used for that frame, minus the *true* hand pose, both
  expressed in Σ_E0 (Eq. 15) as ψ = [x, y, z, ε1, ε2, ε3]. Positions in mm in the output.
* RMS per component (Eq. 17-18) over the whole run and over the steady-state window, which is the second
  half of the run (for E2 that is at least one whole period of the goal for T <= duration/2).
* Settling time (``settling``; the one definition, also used by the gain tuning and the kinematic-loop tests):
  the earliest time after which every position component of ᴱ⁰Δψ stays within ±5 mm and every ε component
  within ±0.005 until the end of the run; reported for position, orientation and both (None: never).
* Recognition error: the estimate ᶜT̂_M against the true ᶜT_M of the same frame (mm, degrees).
* Target-twist error (beyond the paper): the recogniser's estimate of the marker's own twist ʷφ̇_M
  (PoseEstimate.target_twist, on the frames where target_twist_valid) against the true twist derived from
  /ground_truth/w_T_m by central differences over neighbouring frames (evaluation only).
* Timing: image→pose and image→command latency from the publishers' source timestamps (the camera info
  published with each image, the PoseEstimate and the command answering that frame).
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pinocchio as pin

from vs_interfaces.contract import TOPIC_TYPES, TOPICS, W_T_E0
from vs_interfaces.se3 import as_se3, se3_to_psi

from .history import History, MissingTopicError, Recording
from .statistics import band_oscillation, window_mean

COMPONENTS = ("x", "y", "z", "eps1", "eps2", "eps3")
POSITION_BAND_M = 0.005
ORIENTATION_BAND = 0.005


def rms(a: np.ndarray) -> np.ndarray:
    """Root mean square per column (Eq. 17-18)."""
    a = np.asarray(a, dtype=float)
    return np.sqrt(np.mean(a * a, axis=0))


def settling_time(t: np.ndarray, err: np.ndarray, band) -> float | None:
    """Earliest time after which |err| <= band (per column) holds until the end; None if never."""
    t = np.asarray(t, float)
    e = np.abs(np.asarray(err, float).reshape(len(t), -1))
    inside = np.all(e <= np.asarray(band, float), axis=1)
    if len(t) == 0 or not inside[-1]:
        return None
    outside = np.nonzero(~inside)[0]
    if len(outside) == 0:
        return float(t[0])
    return float(t[outside[-1] + 1])


def settling(
    h: History,
    signal: str = "e0_dpsi",
    *,
    position_band: float = POSITION_BAND_M,
    orientation_band: float = ORIENTATION_BAND,
) -> dict[str, float | None]:
    """Settling times [s from the first row] of a pose-error signal ψ (n, 6): position (x, y, z within
    ±position_band), orientation (ε within ±orientation_band) and both; None where it never settles."""
    t = h.t - h.t[0] if len(h) else h.t
    err = h[signal]
    band_p, band_o = [position_band] * 3, [orientation_band] * 3
    return {
        "position_s": settling_time(t, err[:, :3], band_p),
        "orientation_s": settling_time(t, err[:, 3:], band_o),
        "all_s": settling_time(t, err, band_p + band_o),
    }


def position_norm(psi: np.ndarray) -> np.ndarray:
    """|Δr| per row of a pose error ψ (n, 6) [m]."""
    return np.linalg.norm(np.asarray(psi, float)[:, :3], axis=1)


def orientation_norm(psi: np.ndarray) -> np.ndarray:
    """|Δε| per row of a pose error ψ (n, 6)."""
    return np.linalg.norm(np.asarray(psi, float)[:, 3:], axis=1)


def overshoot(err: np.ndarray, min_initial: float = 1e-3) -> np.ndarray:
    """Per component of an error signal (n, k): how far it went past zero, against the sign of its start
    (0 where it never crossed, or where the start was below ``min_initial``)."""
    err = np.asarray(err, float)
    d0 = err[0]
    past = -err * np.sign(d0)
    out = np.maximum(past.max(axis=0), 0.0)
    out[np.abs(d0) < min_initial] = 0.0
    return out


def reversals(t: np.ndarray, command: np.ndarray, window_start: float = 0.0, min_step: float = 1e-4) -> int:
    """Sign changes of a command (n, k) (any column, |value| > min_step) at t >= window_start: a count of
    oscillation in the command."""
    v = np.asarray(command, float)[np.asarray(t) >= window_start]
    s = np.sign(np.where(np.abs(v) > min_step, v, 0.0))
    n = 0
    for j in range(v.shape[1]):
        nz = s[:, j][s[:, j] != 0]
        n += int(np.count_nonzero(np.diff(nz)))
    return n


def _join(*stamp_arrays: np.ndarray) -> np.ndarray:
    common = stamp_arrays[0]
    for s in stamp_arrays[1:]:
        common = np.intersect1d(common, s)
    return common


def hand_pose_error(rec: Recording) -> History:
    """Eq. (16) on the frames where all inputs exist: a ``History`` (t = frame stamps [s]) with the signals
    ``e0_dpsi`` (ᴱ⁰Δψ, n × 6), ``e0_psi_d`` (ᴱ⁰ψ_Ed) and ``e0_psi`` (ᴱ⁰ψ_E)."""
    s_c, w_T_c = rec.poses(TOPICS.gt_w_T_c)
    s_m, w_T_m = rec.poses(TOPICS.gt_w_T_m)
    s_g, cd_T_m = rec.poses(TOPICS.servo_active_goal)
    common = _join(s_c, s_m, s_g)
    ic = {int(s): i for i, s in enumerate(s_c)}
    im = {int(s): i for i, s in enumerate(s_m)}
    ig = {int(s): i for i, s in enumerate(s_g)}
    e0_T_w = as_se3(W_T_E0).inverse()
    psi_d, psi_a = [], []
    for s in common:
        w_T_cd = w_T_m[im[int(s)]] * cd_T_m[ig[int(s)]].inverse()  # Eq. (4)
        psi_d.append(se3_to_psi(e0_T_w * w_T_cd))
        psi_a.append(se3_to_psi(e0_T_w * w_T_c[ic[int(s)]]))
    psi_d, psi_a = np.array(psi_d).reshape(-1, 6), np.array(psi_a).reshape(-1, 6)
    return History(common * 1e-9, {"e0_dpsi": psi_d - psi_a, "e0_psi_d": psi_d, "e0_psi": psi_a})


#: an estimate "near the truth" (issue #28 item 2): within 5 mm (position) and 0.005 (ε) of it
NEAR_POSITION_M = 0.005
NEAR_EPS = 0.005


def near_mask(seen: np.ndarray, truth: np.ndarray) -> np.ndarray:
    """Per frame, whether the estimate ``seen`` (n, 6) lies near the ``truth`` (n, 6), both ᶜψ_M: within
    ``NEAR_POSITION_M`` in position and ``NEAR_EPS`` in ε (Euclidean norms)."""
    d = np.asarray(seen, float) - np.asarray(truth, float)
    return (np.linalg.norm(d[:, :3], axis=1) <= NEAR_POSITION_M) & (np.linalg.norm(d[:, 3:], axis=1) <= NEAR_EPS)


def near_truth(t: np.ndarray, seen: np.ndarray, truth: np.ndarray) -> dict[str, Any]:
    """How many frames' estimates lie near the truth (``near_mask``), the frames at times ``t`` [s].
    Acquisition is the first near frame; the fraction after it counts that frame and every later one."""
    near = near_mask(seen, truth)
    first = int(np.argmax(near)) if near.any() else None
    return {
        "position_m": NEAR_POSITION_M,
        "eps": NEAR_EPS,
        "fraction": round(float(np.mean(near)), 5) if len(near) else None,
        "acquired_s": None if first is None else round(float(t[first] - t[0]), 6),
        "fraction_after_acquisition": None if first is None else round(float(np.mean(near[first:])), 5),
    }


def recognition_error(rec: Recording) -> dict:
    s_e, est, fit, valid = rec.estimates()
    s_g, gt = rec.poses(TOPICS.gt_c_T_m)
    ig = {int(s): i for i, s in enumerate(s_g)}
    pos, ang, per_axis = [], [], []
    for i, s in enumerate(s_e):
        j = ig.get(int(s))
        if j is None or not valid[i]:
            continue
        d = est[i].translation - gt[j].translation
        per_axis.append(d)
        pos.append(np.linalg.norm(d))
        ang.append(np.degrees(np.linalg.norm(pin.log3(est[i].rotation.T @ gt[j].rotation))))
    out = {"frames_compared": len(pos), "invalid_fraction": float(np.mean(~valid)) if len(valid) else None}
    if pos:
        pos_mm, per_mm = 1000 * np.array(pos), 1000 * np.abs(np.array(per_axis))
        out["position_error_mm"] = _stats(pos_mm)
        out["position_error_mm_per_axis_median"] = dict(zip("xyz", np.median(per_mm, axis=0).round(3).tolist()))
        out["orientation_error_deg"] = _stats(np.array(ang))
    # the recognition's lag behind the truth (every published estimate, valid or not, on the frames with ground
    # truth), as the hand's lag is measured; from when the marker starts to move in the world (E3's turn), else
    # over the whole run
    common = [(i, ig[int(s)]) for i, s in enumerate(s_e) if int(s) in ig]
    if len(common) >= 10:
        t = np.array([s_e[i] for i, _ in common], float) * 1e-9
        truth = np.array([se3_to_psi(gt[j]) for _, j in common])
        seen = np.array([se3_to_psi(est[i]) for i, _ in common])
        out["near"] = near_truth(t, seen, truth)
        s_m, w_T_m = rec.poses(TOPICS.gt_w_T_m)
        t_move = None
        if len(s_m):
            t_m = np.asarray(s_m, float) * 1e-9
            t_move = moving_from(t_m - t_m[0], np.array([se3_to_psi(p) for p in w_T_m]))
            t_move = None if t_move is None else t_move + t_m[0]
        w = np.ones(len(t), bool) if t_move is None else t >= t_move
        if w.sum() >= 10:
            out["lag_s"] = tracking_lag(t[w] - t[w][0], truth[w], seen[w])
    return out


def true_marker_twist(rec: Recording) -> tuple[np.ndarray, np.ndarray]:
    """(stamps [ns], (n, 6) [ʷṙ_M; ʷω_M]) of the true marker from /ground_truth/w_T_m: central differences
    over the neighbouring samples (ω from the rotation log, in Σ_W); the first and last samples are dropped."""
    s_m, w_T_m = rec.poses(TOPICS.gt_w_T_m)
    if len(s_m) < 3:
        return np.zeros(0, dtype=np.int64), np.zeros((0, 6))
    out = []
    for i in range(1, len(s_m) - 1):
        dt = (int(s_m[i + 1]) - int(s_m[i - 1])) * 1e-9
        if dt <= 0:
            out.append(np.full(6, np.nan))
            continue
        v = (w_T_m[i + 1].translation - w_T_m[i - 1].translation) / dt
        w = pin.log3(w_T_m[i + 1].rotation @ w_T_m[i - 1].rotation.T) / dt
        out.append(np.concatenate([v, w]))
    return np.asarray(s_m[1:-1]), np.array(out)


def target_twist_error(rec: Recording) -> dict:
    """The recogniser's target-twist estimate against the true twist (mm/s, mrad/s)."""
    st = rec.stream(TOPICS.pose_estimate)
    if not st.msgs or not hasattr(st.msgs[0], "target_twist_valid"):
        return {"note": "the recording's PoseEstimate has no target_twist (recorded before the field existed)"}
    valid = np.array([bool(m.target_twist_valid) for m in st.msgs])
    out: dict = {"valid_fraction": round(float(np.mean(valid)), 4) if len(valid) else None}
    if valid.any():
        out["first_valid_s"] = round(float((st.stamps[np.argmax(valid)] - st.stamps[0]) * 1e-9), 3)
    s_t, truth = true_marker_twist(rec)
    it = {int(s): i for i, s in enumerate(s_t)}
    err, est_rows, true_rows = [], [], []
    for m, s, ok in zip(st.msgs, st.stamps, valid):
        j = it.get(int(s))
        if not ok or j is None or not np.all(np.isfinite(truth[j])):
            continue
        t = m.target_twist
        e = np.array([t.linear.x, t.linear.y, t.linear.z, t.angular.x, t.angular.y, t.angular.z])
        err.append(e - truth[j])
        est_rows.append(e)
        true_rows.append(truth[j])
    out["frames_compared"] = len(err)
    if err:
        err, true_rows = np.array(err), np.array(true_rows)
        r = rms(err)
        out["rms_error"] = {
            "units": "linear mm/s, angular mrad/s (Σ_W)",
            **{k: round(float(v) * 1000, 3) for k, v in zip(("vx", "vy", "vz", "wx", "wy", "wz"), r)},
        }
        out["rms_true"] = {
            k: round(float(v) * 1000, 3) for k, v in zip(("vx", "vy", "vz", "wx", "wy", "wz"), rms(true_rows))
        }
        out["linear_error_mm_s"] = _stats(1000 * np.linalg.norm(err[:, :3], axis=1))
        out["angular_error_mrad_s"] = _stats(1000 * np.linalg.norm(err[:, 3:], axis=1))
    return out


def _stats(a: np.ndarray) -> dict:
    a = np.asarray(a, float)
    return {
        "median": round(float(np.median(a)), 4),
        "p95": round(float(np.percentile(a, 95)), 4),
        "p99": round(float(np.percentile(a, 99)), 4),
        "max": round(float(np.max(a)), 4),
        "mean": round(float(np.mean(a)), 4),
    }


def timing(rec: Recording) -> dict:
    out: dict = {}
    if not rec.has(TOPICS.left_info):
        return {"note": f"{TOPICS.left_info} not recorded: no latency figures"}
    info = rec.stream(TOPICS.left_info)
    frame_pub = {int(s): int(p) for s, p in zip(info.stamps, info.pub_ns)}
    out["frames"] = len(frame_pub)
    for key, topic in (("image_to_pose_ms", TOPICS.pose_estimate), ("image_to_command_ms", TOPICS.joint_command)):
        if not rec.has(topic):
            continue
        st = rec.stream(topic)
        lat = [(int(p) - frame_pub[int(s)]) * 1e-6 for s, p in zip(st.stamps, st.pub_ns) if int(s) in frame_pub]
        if lat:
            out[key] = _stats(np.array(lat))
        answered = {int(s) for s in st.stamps}
        out[key.replace("_ms", "_missing_frames")] = int(sum(1 for s in frame_pub if s not in answered))
    if rec.has(TOPICS.clock):
        c = rec.stream(TOPICS.clock)
        sim = (c.stamps[-1] - c.stamps[0]) * 1e-9
        wall = (c.log_ns[-1] - c.log_ns[0]) * 1e-9
        out["real_time_factor"] = round(float(sim / wall), 4) if wall > 0 else None
        out["sim_duration_s"] = round(float(sim), 3)
        out["wall_duration_s"] = round(float(wall), 3)
    return out


def tracking_lag(t: np.ndarray, desired: np.ndarray, actual: np.ndarray, max_lag_s: float = 3.0) -> dict:
    """Lag [s] of the actual hand pose behind the desired one, per component, by cross-correlation."""
    out = {}
    if len(t) < 10:
        return out
    dt = float(np.median(np.diff(t)))
    n = int(max_lag_s / dt)
    for k, name in enumerate(COMPONENTS):
        d = desired[:, k] - desired[:, k].mean()
        a = actual[:, k] - actual[:, k].mean()
        if np.std(d) < 1e-9:
            continue
        lags = range(0, min(n, len(t) // 2))
        corr = [float(np.dot(d[: len(d) - L], a[L:])) for L in lags]
        out[name] = round(float(np.argmax(corr) * dt), 4)
    return out


#: the desired hand pose has started to move (E2's goal, E3's turning target) once it is this far from its first
MOVING_POSITION_M, MOVING_EPS = 1e-3, 1e-3


def moving_from(t: np.ndarray, desired: np.ndarray) -> float | None:
    """The first time [s] the desired hand pose is ``MOVING_POSITION_M`` / ``MOVING_EPS`` from where it started
    (None: it never moves, E1): E3's target stands still while the hand converges, then turns."""
    d = desired - desired[0]
    moved = (np.linalg.norm(d[:, :3], axis=1) > MOVING_POSITION_M) | (np.linalg.norm(d[:, 3:], axis=1) > MOVING_EPS)
    return float(t[int(np.argmax(moved))]) if moved.any() else None


def _components(v: np.ndarray) -> dict:
    v = np.asarray(v, float)
    return {c: (round(float(v[i]) * 1000, 3) if i < 3 else round(float(v[i]), 5)) for i, c in enumerate(COMPONENTS)}


GROUND_TRUTH_TOPICS = (TOPICS.gt_w_T_c, TOPICS.gt_w_T_m)


def servo_error(rec: Recording) -> dict[str, Any]:
    """The servo's own pose error ᶜT_{C,Cd} (Eq. 6, /servo/status): what a recording without ground truth (a
    real arm's) still tells about convergence. RMS, final value and settling in the same bands as the hand error."""
    st = rec.stream(TOPICS.servo_status)
    t = (st.stamps - st.stamps[0]) * 1e-9
    e = np.array(
        [
            [
                m.position_error.x,
                m.position_error.y,
                m.position_error.z,
                m.orientation_error.x,
                m.orientation_error.y,
                m.orientation_error.z,
            ]
            for m in st.msgs
        ],
        dtype=float,
    )
    band_p, band_o = [POSITION_BAND_M] * 3, [ORIENTATION_BAND] * 3
    half = t >= t[-1] / 2.0
    return {
        "units": "x, y, z in mm; eps1..3 dimensionless",
        "cycles": len(t),
        "rms_whole": _components(rms(e)),
        "rms_steady": _components(rms(e[half])),
        "final": _components(e[-1]),
        "settling": {
            "position_s": _seconds(settling_time(t, e[:, :3], band_p)),
            "orientation_s": _seconds(settling_time(t, e[:, 3:], band_o)),
            "all_s": _seconds(settling_time(t, e, band_p + band_o)),
        },
    }


def _seconds(v: float | None) -> float | None:
    """A time figure rounded to the microsecond (frame stamps are whole ns; the float sums are not)."""
    return None if v is None else round(float(v), 6)


def estimate_figures(rec: Recording) -> dict[str, Any]:
    """What the estimates say of themselves: invalid fraction, frames the recogniser skipped."""
    st = rec.stream(TOPICS.pose_estimate)
    valid = np.array([bool(m.valid) for m in st.msgs])
    return {
        "frames": len(valid),
        "invalid_fraction": round(float(np.mean(~valid)), 5),
        "dropped_frames": int(sum(int(getattr(m, "dropped_frames", 0)) for m in st.msgs)),
    }


def _oscillation(t_rel: np.ndarray, err_mm: np.ndarray) -> dict[str, Any]:
    """``statistics.band_oscillation`` of the position error [mm] in the settling band, rounded."""
    osc = band_oscillation(t_rel.tolist(), err_mm.tolist(), [POSITION_BAND_M * 1000.0] * 3)
    return {
        "band_mm": POSITION_BAND_M * 1000.0,
        "first_entry_s": None if osc["first_entry_s"] is None else round(float(osc["first_entry_s"]), 4),
        "band_exits": osc["band_exits"],
        "duration_s": None if osc["duration_s"] is None else round(float(osc["duration_s"]), 4),
        "amplitude_mm": None if osc["amplitude"] is None else round(float(osc["amplitude"]), 3),
    }


def compute_figures(rec: Recording) -> dict:
    """All figures of one run as plain data (what ``vs-analyze`` writes to JSON). A recording without the
    /ground_truth topics (e.g. a real arm's, ``ros2 bag record``) gets every figure it allows; the ground-truth
    ones say ``{"unavailable": why}``."""
    rec.require(
        {TOPICS.pose_estimate: TOPIC_TYPES[TOPICS.pose_estimate]},
        {t: TOPIC_TYPES[t] for t in (TOPICS.servo_status, TOPICS.servo_active_goal, *GROUND_TRUTH_TOPICS)},
    )
    fig: dict = {"file": str(rec.path), "truncated": rec.truncated, "warnings": list(rec.warnings)}
    if len(rec.parts) > 1:
        fig["parts"] = [str(p) for p in rec.parts]
    run = rec.run_info
    fig["run"] = {k: run.get(k) for k in ("scenario", "mff", "seed", "clock_mode", "duration", "git_commit")}
    # Eq. (14)
    s_e, _est, fit, valid = rec.estimates()
    fig["fitness_mean"] = round(float(np.mean(fit)), 5)
    # the same over the second half of the run (acquisition left out, alike in runs of any length)
    t_e = (s_e - s_e[0]) * 1e-9
    steady = window_mean(t_e.tolist(), fit.tolist(), float(t_e[-1]) / 2.0)
    fig["fitness_mean_steady"] = None if steady is None else round(steady, 5)
    fig["generations"] = int(len(fit))
    fig["estimates"] = estimate_figures(rec)
    fig["servo_error"] = (
        servo_error(rec)
        if rec.has(TOPICS.servo_status)
        else {"unavailable": f"{TOPICS.servo_status} is not in the recording"}
    )
    missing = [tp for tp in GROUND_TRUTH_TOPICS if not rec.has(tp)]
    if missing:
        why: dict[str, Any] = {"unavailable": f"no ground truth in the recording ({', '.join(missing)} missing)"}
        fig["ground_truth"] = False
        for key in ("hand_error", "settling", "tracking_lag_s", "recognition", "target_twist"):
            fig[key] = dict(why)
        _servo_states(rec, fig)
        fig["timing"] = timing(rec)
        fig["recording"] = recording_losses(rec, fig["timing"])
        fig["warnings"] += fig["recording"]["warnings"]
        return fig
    fig["ground_truth"] = True
    hist = hand_pose_error(rec)
    t, dpsi, psi_d, psi_a = hist.t, hist.e0_dpsi, hist.e0_psi_d, hist.e0_psi
    if len(t) == 0:
        raise MissingTopicError(
            f"{TOPICS.gt_w_T_c} / {TOPICS.gt_w_T_m} / {TOPICS.servo_active_goal} on common frames", rec.path
        )
    t_rel = t - t[0]
    half = t_rel >= t_rel[-1] / 2.0
    t_move = moving_from(t_rel, psi_d)
    moving = np.ones(len(t_rel), bool) if t_move is None else t_rel >= t_move
    fig["hand_error"] = {
        "units": "x, y, z in mm; eps1..3 dimensionless (quaternion vector part)",
        "rms_whole": _components(rms(dpsi)),  # Eq. (17)-(18)
        "rms_steady": _components(rms(dpsi[half])),
        # the signed mean over the same window: a steady offset (a bias of the estimate the loop settles on)
        "mean_steady": _components(dpsi[half].mean(axis=0)),
        "steady_window_s": [round(float(t_rel[half][0]), 3), round(float(t_rel[-1]), 3)],
        "final": _components(dpsi[-1]),
        "max_abs": _components(np.max(np.abs(dpsi), axis=0)),
        # how far the hand went past the goal (largest position component, against the sign of its start): the
        # oscillation figure of E1's claim "MFF oscillates less" [mm]
        "overshoot_position_mm": round(1000 * float(np.max(overshoot(dpsi[:, :3]))), 3),
        # E1's "oscillates less" as the paper describes it (sustained, 6 s to 28 s): exits from the position
        # band after first entering it, first entry to last return, the largest error after the first entry
        "oscillation": _oscillation(t_rel, dpsi[:, :3] * 1000.0),
        # while the desired pose moves (E3: the turn, after the hand converged on the still target; None in E1)
        "moving_from_s": None if t_move is None else round(t_move, 4),
        "rms_moving": None if t_move is None else _components(rms(dpsi[moving])),
    }
    fig["settling"] = {"band": {"position_mm": POSITION_BAND_M * 1000, "eps": ORIENTATION_BAND}, **settling(hist)}
    fig["tracking_lag_s"] = tracking_lag(t_rel[moving], psi_d[moving], psi_a[moving])  # while the goal moves
    try:
        fig["recognition"] = recognition_error(rec)
    except MissingTopicError as exc:
        fig["recognition"] = {"note": str(exc)}
    try:
        fig["target_twist"] = target_twist_error(rec)
    except MissingTopicError as exc:
        fig["target_twist"] = {"note": str(exc)}
    _servo_states(rec, fig)
    fig["timing"] = timing(rec)
    fig["recording"] = recording_losses(rec, fig["timing"])
    fig["warnings"] += fig["recording"]["warnings"]
    return fig


def _servo_states(rec: Recording, fig: dict[str, Any]) -> None:
    if rec.has(TOPICS.servo_status):
        states = np.array([m.state for m in rec.stream(TOPICS.servo_status).msgs])
        fig["servo_states"] = {
            name: round(float(np.mean(states == code)), 4)
            for code, name in (
                (0, "TRACKING"),
                (1, "HOLDING_LOST_TARGET"),
                (2, "LIMIT"),
                (3, "STOPPED"),
                (4, "WAITING"),
            )
        }


def recording_losses(rec: Recording, tim: dict) -> dict:
    """What the recording lacks: messages the recorder never received (its ``lost`` metadata: publisher
    sequence numbers it did not see) and camera frames without an estimate / a command in the recording."""
    import json

    meta = rec.metadata.get("lost")
    lost = {t: json.loads(v) for t, v in (meta or {}).items() if t not in ("total", "not_counted")}
    out: dict = {
        "lost_by_topic": lost,
        "lost_total": int(meta["total"]) if meta and "total" in meta else None,
        "frames_without_estimate": tim.get("image_to_pose_missing_frames"),
        "frames_without_command": tim.get("image_to_command_missing_frames"),
        "warnings": [],
    }
    if meta is None:
        out["warnings"].append(
            "the recording has no 'lost' record (recorder killed, or an older recorder): "
            "what it may have missed is unknown"
        )
    elif out["lost_total"]:
        out["warnings"].append(f"the recorder lost {out['lost_total']} messages: {lost}")
    for key, what in (("frames_without_estimate", "estimate"), ("frames_without_command", "command")):
        if out[key]:
            out["warnings"].append(f"{out[key]} of {tim.get('frames')} recorded frames have no {what} in the recording")
    return out
