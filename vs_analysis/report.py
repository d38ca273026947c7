"""Write a run's figures as JSON, a Markdown summary and PNG plots in the style of the paper's figures."""

from __future__ import annotations

import json
from pathlib import Path

from vs_interfaces.contract import TOPICS

from .history import Recording, load_recording
from .metrics import COMPONENTS, compute_figures, hand_pose_error

UNITS = ("mm", "mm", "mm", "", "", "")


def plot_hand_error(rec: Recording, path: Path, title: str = "") -> Path:
    """Six error components of ᴱ⁰Δψ against time (the paper's Fig. 8-style plot)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    hist = hand_pose_error(rec)
    t, dpsi = hist.t - hist.t[0], hist.e0_dpsi
    fig, axes = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    for k in range(3):
        axes[0].plot(t, 1000 * dpsi[:, k], label=f"Δ{COMPONENTS[k]}")
    for k in range(3, 6):
        axes[1].plot(t, dpsi[:, k], label=f"Δ{COMPONENTS[k].replace('eps', 'ε')}")
    axes[0].set_ylabel("position error [mm]")
    axes[1].set_ylabel("orientation error ε [-]")
    axes[1].set_xlabel("time [s]")
    for ax in axes:
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper right", ncol=3, fontsize=8)
    axes[0].set_title(title or f"hand pose error ᴱ⁰Δψ — {rec.path.name}")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def plot_desired_actual(rec: Recording, path: Path, title: str = "") -> Path:
    """Desired vs actual hand pose in Σ_E0 (the paper's moving-target plots)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    hist = hand_pose_error(rec)
    t, d, a = hist.t - hist.t[0], hist.e0_psi_d, hist.e0_psi
    fig, axes = plt.subplots(3, 2, figsize=(10, 7), sharex=True)
    for k in range(6):
        ax = axes[k % 3, k // 3]
        scale = 1000 if k < 3 else 1
        ax.plot(t, scale * d[:, k], "--", label="desired")
        ax.plot(t, scale * a[:, k], label="actual")
        ax.set_ylabel(f"{COMPONENTS[k].replace('eps', 'ε')} {('[' + UNITS[k] + ']') if UNITS[k] else ''}")
        ax.grid(True, alpha=0.3)
    axes[0, 0].legend(fontsize=8)
    axes[2, 0].set_xlabel("time [s]")
    axes[2, 1].set_xlabel("time [s]")
    fig.suptitle(title or f"desired vs actual hand pose in Σ_E0 — {rec.path.name}")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def plot_fitness(rec: Recording, path: Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    st = rec.stream(TOPICS.pose_estimate)
    t = (st.stamps - st.stamps[0]) * 1e-9
    fig, ax = plt.subplots(figsize=(8, 3))
    ax.plot(t, [m.fitness for m in st.msgs])
    ax.set_xlabel("time [s]")
    ax.set_ylabel("best fitness F")
    ax.set_ylim(0, 1)
    ax.grid(True, alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


TABLE_HEADER = ["| window | " + " | ".join(["x [mm]", "y [mm]", "z [mm]", "ε1", "ε2", "ε3"]) + " |", "|---" * 7 + "|"]


def _table(title: str, figures: dict, rows: tuple[tuple[str, str], ...]) -> list[str]:
    """A section with one table of the six pose components: a row for each (figure key, row label)."""
    lines = [f"## {title}", "", *TABLE_HEADER]
    for key, label in rows:
        lines.append(f"| {label} | " + " | ".join(f"{figures[key][c]:g}" for c in COMPONENTS) + " |")
    return lines


def _section(title: str, *items: str) -> list[str]:
    return ["", f"## {title}", "", *items]


def markdown(fig: dict) -> str:
    he = fig["hand_error"]
    lines = [
        f"# Run analysis: {fig['run'].get('scenario')} (MFF {fig['run'].get('mff')})",
        "",
        f"- file: `{fig['file']}`{' (truncated)' if fig['truncated'] else ''}",
        f"- generations: {fig['generations']}, F̄ (Eq. 14) = {fig['fitness_mean']:.4f}",
        "",
    ]
    se = fig.get("servo_error", {})
    if "rms_whole" in se:
        rows = (("rms_whole", "whole run"), ("rms_steady", "second half"), ("final", "final value"))
        lines += _table("The servo's own pose error ᶜT_{C,Cd} (Eq. 6, from /servo/status)", se, rows)
        lines += ["", f"- settling: {se['settling']}", ""]
    if "estimates" in fig:
        lines += [f"- estimates: {fig['estimates']}", ""]
    ground_truth = "unavailable" not in he
    if ground_truth:
        lines += _ground_truth_sections(fig)
    else:
        lines += [
            "## Ground-truth figures",
            "",
            f"Unavailable: {he['unavailable']} (hand pose error in Σ_E0, "
            "settling, tracking lag, recognition error, target twist).",
            "",
        ]
        if "servo_states" in fig:
            lines.append(f"- servo states (fraction of cycles): {fig['servo_states']}")
    lines += _section("Timing", f"- {json.dumps(fig['timing'])}")
    r = fig.get("recording")
    if r:  # losses are a property of the recording: reported with or without ground truth
        lines += _section(
            "Recording",
            f"- messages the recorder lost: {r['lost_total']} {r['lost_by_topic'] or ''}",
            f"- recorded frames without an estimate: {r['frames_without_estimate']}, without a command: "
            f"{r['frames_without_command']}",
        )
    if fig["warnings"]:
        lines += _section("Warnings", *(f"- {w}" for w in fig["warnings"]))
    return "\n".join(lines) + "\n"


def _ground_truth_sections(fig: dict) -> list[str]:
    """Hand pose error, settling, tracking lag, recognition error, servo states, target twist."""
    he = fig["hand_error"]
    rows = (
        ("rms_whole", "whole run"),
        ("rms_steady", f"steady {he['steady_window_s']} s"),
        ("final", "final value"),
        ("max_abs", "max |.|"),
    )
    lines = _table("Hand pose error ᴱ⁰Δψ, RMS (Eq. 16-18)", he, rows)
    s = fig["settling"]
    lines += _section(
        f"Settling (band ±{s['band']['position_mm']:g} mm, ±{s['band']['eps']:g} in ε)",
        f"- position: {s['position_s']} s, orientation: {s['orientation_s']} s, all: {s['all_s']} s",
    )
    if fig.get("tracking_lag_s"):
        lines.append(f"- tracking lag (cross-correlation, desired → actual): {fig['tracking_lag_s']}")
    rec = fig.get("recognition", {})
    if "position_error_mm" in rec:
        lines += _section(
            "Recognition error (estimate vs ground truth)",
            f"- position [mm]: {rec['position_error_mm']}, per-axis median {rec['position_error_mm_per_axis_median']}",
            f"- orientation [deg]: {rec['orientation_error_deg']}",
            f"- invalid estimates: {100 * rec['invalid_fraction']:.1f} %",
        )
    if "servo_states" in fig:
        lines.append(f"- servo states (fraction of cycles): {fig['servo_states']}")
    tt = fig.get("target_twist", {})
    if "rms_error" in tt:
        lines += _section(
            "Target-twist estimate vs the true twist (from /ground_truth/w_T_m)",
            f"- valid on {100 * tt['valid_fraction']:.1f} % of the frames "
            f"(first at {tt.get('first_valid_s')} s), "
            f"{tt['frames_compared']} compared",
            f"- RMS error {tt['rms_error']} (true twist RMS {tt['rms_true']})",
        )
    return lines


def analyze_to(mcap: str | Path, out_dir: str | Path, *, plots: bool = True) -> dict:
    """Analyse one MCAP; write ``figures.json``, ``summary.md`` and PNG plots into ``out_dir``."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    rec = load_recording(mcap)
    fig = compute_figures(rec)
    stem = Path(mcap).stem
    if plots:
        fig["plots"] = [str(plot_fitness(rec, out / f"{stem}_fitness.png"))]
        if fig.get("ground_truth", True):
            fig["plots"] += [
                str(plot_hand_error(rec, out / f"{stem}_hand_error.png")),
                str(plot_desired_actual(rec, out / f"{stem}_desired_vs_actual.png")),
            ]
    (out / f"{stem}_figures.json").write_text(json.dumps(fig, indent=2, default=float))
    (out / f"{stem}_summary.md").write_text(markdown(fig))
    return fig


def _s(v) -> str:
    return "not settled" if v is None else f"{v:.2f} s"


def short_summary(fig: dict) -> str:
    lines = [f"F̄ = {fig['fitness_mean']:.4f} over {fig['generations']} generations"]
    he, s = fig["hand_error"], fig["settling"]
    if "unavailable" in he:
        lines.append(f"hand error, settling, recognition error: unavailable ({he['unavailable']})")
    else:
        f = he["final"]
        lines += [
            f"final hand error: x {f['x']:.1f} y {f['y']:.1f} z {f['z']:.1f} mm, "
            f"ε {f['eps1']:.4f} {f['eps2']:.4f} {f['eps3']:.4f}",
            "RMS (whole run): " + ", ".join(f"{c} {he['rms_whole'][c]:.4g}" for c in COMPONENTS),
            f"settling: position {_s(s['position_s'])}, orientation {_s(s['orientation_s'])}",
        ]
    se = fig.get("servo_error", {})
    if "settling" in se:
        f = se["final"]
        lines.append(
            f"servo's own pose error (/servo/status): final x {f['x']:.1f} y {f['y']:.1f} z {f['z']:.1f} mm; "
            f"settling position {_s(se['settling']['position_s'])}, "
            f"orientation {_s(se['settling']['orientation_s'])}"
        )
    est = fig.get("estimates", {})
    if est:
        lines.append(
            f"estimates: invalid {100 * est['invalid_fraction']:.1f} %, "
            f"frames dropped by the recogniser {est['dropped_frames']}"
        )
    rec = fig.get("recognition", {})
    if "position_error_mm" in rec:
        lines.append(
            f"recognition error: median {rec['position_error_mm']['median']:.1f} mm, "
            f"{rec['orientation_error_deg']['median']:.2f} deg; invalid {100 * rec['invalid_fraction']:.1f} %"
        )
    tt = fig.get("target_twist", {})
    if "linear_error_mm_s" in tt:
        lines.append(
            f"target twist estimate: valid {100 * tt['valid_fraction']:.1f} %, error median "
            f"{tt['linear_error_mm_s']['median']:.1f} mm/s, {tt['angular_error_mrad_s']['median']:.1f} mrad/s"
        )
    r = fig.get("recording")
    if r:  # what the recording lacks, zeros included (a run that lost nothing says so too)
        frames = (fig.get("timing") or {}).get("frames")
        n = {k: "unknown" if r.get(k) is None else r[k] for k in r}
        lines.append(
            f"recording: messages the recorder lost {n['lost_total']}; of {frames} recorded frames, without an "
            f"estimate {n['frames_without_estimate']}, without a command {n['frames_without_command']}"
        )
    if fig.get("warnings"):
        lines += [f"warning: {w}" for w in fig["warnings"]]
    return "\n".join(lines)


def summarize_run(mcap: str | Path, out_dir: str | Path) -> str:
    """What vs-run prints after a run: analyse, write the files, return a short text summary."""
    fig = analyze_to(mcap, Path(out_dir) / "analysis")
    return short_summary(fig) + f"\nanalysis written to {Path(out_dir) / 'analysis'}"
