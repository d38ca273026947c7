"""The reproduction's plots in the paper's figure style, into docs/results/ (matplotlib, Agg):

* ``e1_hand_pose.png`` -- E1: the hand pose ᴱ⁰ψ_E against time, with and without MFF on the same axes (one row
  per preset; position left, ε right; the goal dotted in both), from each condition's first seed's MCAP;
* ``e2_table3.png`` -- E2: Table 3 as bars per period (F̄ and RMS x, y, z), the paper's beside ours (mean ± std
  over the seeds), from results.json; the colour is the variant, the hatch and lightness the source (the paper's
  Table 3, or which preset of ours), so every (source, variant) bar has its own style and legend entry;
* ``e3_turn.png`` -- E3: the target's heading and the hand's (both about z_W, from the ground truth) against time,
  with and without MFF, the lag of each from results.json in the legend.

The MCAP plots are skipped (and say so) when the runs' MCAPs are not on this machine.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from . import runs as rn
from .results_doc import complete
from .statistics import format_stat

STYLE = {
    "no_mff": ("tab:red", "--"),
    "mff": ("tab:blue", "-"),
    "mff_ff": ("tab:green", "-."),
    "mff_target": ("tab:purple", ":"),
}
#: E2 bars: source -> (lightness: 0 the variant's colour, 1 white; hatch). "" is the paper's own Table 3.
SOURCE_STYLE: dict[str, tuple[float, str | None]] = {"": (0.65, "//"), "paper": (0.35, ".."), "suite": (0.0, None)}
OTHER_SOURCE_STYLE = (0.2, "\\\\")
#: margin below the lowest F̄ bar (mean - std) of the E2 plot; the axis starts at a multiple of 0.1 under it
FBAR_MARGIN = 0.05


def _plt() -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _first_runs(results: dict, key: str) -> dict[tuple[str, str], dict]:
    """(preset, variant) -> the run with the lowest seed whose MCAP exists."""
    out: dict[tuple[str, str], dict] = {}
    for raw in results["runs"]:
        r = rn.normalise_run(raw)
        mcap = raw.get("mcap") or raw.get("file")
        if r["key"] != key or not mcap or not Path(mcap).exists():
            continue
        k = (r["preset"], r["variant"])
        if k not in out or r["seed"] < out[k]["seed"]:
            out[k] = r | {"mcap": mcap}
    return out


def _rows(runs: dict[tuple[str, str], dict]) -> list[tuple[int, str, list[tuple[str, dict]]]]:
    """(row, preset, [(variant, run)]) for one figure row per preset."""
    presets = sorted({p for p, _ in runs})
    return [(i, p, [(v, r) for (pp, v), r in sorted(runs.items()) if pp == p]) for i, p in enumerate(presets)]


def _figure(results: dict, key: str, ncols: int, width: float) -> tuple[Any, Any, Any, Any] | None:
    """(rows, pyplot, figure, axes) with one row of axes per preset that has a run of ``key`` here."""
    runs = _first_runs(results, key)
    if not runs:
        return None
    rows = _rows(runs)
    plt = _plt()
    fig, axes = plt.subplots(len(rows), ncols, figsize=(width, 3.6 * len(rows)), squeeze=False, sharex=True)
    return rows, plt, fig, axes


def _lighter(color: str, f: float) -> tuple[float, float, float]:
    """``color`` mixed with white by ``f`` (0: itself, 1: white)."""
    from matplotlib.colors import to_rgb

    return tuple(c + (1.0 - c) * f for c in to_rgb(color))  # type: ignore[return-value]


def fbar_ylim(values: list[tuple[float, float]]) -> tuple[float, float]:
    """The F̄ axis of the E2 plot: from a multiple of 0.1 at least FBAR_MARGIN below the lowest mean - std (never
    below 0) to 1, so that every bar shows (the ``paper`` preset's F̄ is far below the paper's)."""
    lows = [m - s for m, s in values if math.isfinite(m)]
    if not lows:
        return 0.0, 1.0
    return max(0.0, math.floor((min(lows) - FBAR_MARGIN) * 10) / 10), 1.0


def plot_e1(results: dict, path: Path) -> Path | None:
    from .history import load_recording
    from .metrics import hand_pose_error

    got = _figure(results, "e1", 2, 11)
    if got is None:
        return None
    rows, plt, fig, axes = got
    for row, p, variants in rows:
        for v, r in variants:
            h = hand_pose_error(load_recording(r["mcap"]))
            t = h.t - h.t[0]
            color, ls = STYLE.get(v, ("k", ":"))
            for k in range(3):
                axes[row, 0].plot(t, 1000 * h.e0_psi[:, k], ls, color=color, lw=1.2 - 0.3 * k, alpha=1 - 0.25 * k)
                axes[row, 0].plot(t, 1000 * h.e0_psi_d[:, k], ":", color="grey", lw=0.8)
                if k == 0:
                    axes[row, 0].plot([], [], ls, color=color, label=f"{rn.VARIANT_TEXT[v]} (seed {r['seed']})")
            for k in range(3):
                axes[row, 1].plot(t, h.e0_psi[:, 3 + k], ls, color=color, lw=1.2 - 0.3 * k, alpha=1 - 0.25 * k)
                axes[row, 1].plot(t, h.e0_psi_d[:, 3 + k], ":", color="grey", lw=0.8)
        axes[row, 0].set_ylabel(f"{p}: hand x, y, z in Σ_E0 [mm]")
        axes[row, 1].set_ylabel("hand ε1, ε2, ε3")
        axes[row, 0].legend(fontsize=8, loc="upper right")
        for ax in axes[row]:
            ax.grid(True, alpha=0.3)
    for ax in axes[-1]:
        ax.set_xlabel("time [s]")
    fig.suptitle("E1 step response: the hand pose with and without MFF (goal dotted)")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def plot_e2(completed: dict, path: Path) -> Path | None:
    s, t3 = completed["summary"], completed["paper"]["table3"]
    presets = [p for p in rn.presets(s) if any(k in s[p] for k in rn.E2_KEYS)]
    if not presets:
        return None
    plt = _plt()
    cols = (("fbar", "F̄"), ("x", "RMS x [mm]"), ("y", "RMS y [mm]"), ("z", "RMS z [mm]"))
    fig, axes = plt.subplots(1, len(cols), figsize=(15, 4))
    # the paper's own rows are the source "" (a preset may be called "paper": our run of its method)
    bars = [("", v) for v in ("no_mff", "mff")] + [(p, v) for p in presets for v in ("no_mff", "mff", "mff_ff")]
    bars = [b for b in bars if b[0] == "" or any(b[1] in s[b[0]].get(k, {}) for k in rn.E2_KEYS)]
    width = 0.8 / len(bars)
    fbars: list[tuple[float, float]] = []
    for ax, (col, label) in zip(axes, cols, strict=True):
        for i, (src, v) in enumerate(bars):
            means, stds = [], []
            for k in rn.E2_KEYS:
                if src == "":
                    means.append(t3[k][v][col])
                    stds.append(0.0)
                else:
                    st = rn.get(s[src], (k, v, col)) or {}
                    means.append(math.nan if st.get("mean") is None else st["mean"])
                    stds.append(st.get("std") or 0.0)
            x = np.arange(len(rn.E2_KEYS)) + (i - (len(bars) - 1) / 2) * width
            color, _ = STYLE.get(v, ("k", "-"))
            light, hatch = SOURCE_STYLE.get(src, OTHER_SOURCE_STYLE)
            if col == "fbar":
                fbars += list(zip(means, stds, strict=True))
            ax.bar(
                x,
                means,
                width,
                yerr=stds,
                color=_lighter(color, light),
                edgecolor=color,
                linewidth=0.6,
                hatch=hatch,
                label=(f"{rn.PAPER_ROW} (Table 3)" if src == "" else f"ours, preset {src}") + f", {rn.VARIANT_TEXT[v]}",
            )
        ax.set_xticks(np.arange(len(rn.E2_KEYS)), [f"T = {k.removeprefix('e2_T')} s" for k in rn.E2_KEYS])
        ax.set_title(label)
        ax.grid(True, axis="y", alpha=0.3)
        if col != "fbar":
            ax.set_yscale("log")
    axes[0].set_ylim(*fbar_ylim(fbars))
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=min(len(labels), 4), fontsize=8)
    fig.suptitle(
        "E2 (Table 3): the paper's bars (light, hatched //) beside ours (one shade and hatch per preset), "
        "mean ± std over the seeds"
    )
    fig.tight_layout(rect=(0, 0.06 * ((len(labels) + 3) // 4), 1, 1))
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def _yaw(poses: list) -> np.ndarray:
    """Heading about z_W of each pose's z axis (the marker's z_M and the camera's optical axis point along +x_W
    at the start) [deg]."""
    return np.array([math.degrees(math.atan2(p.rotation[1, 2], p.rotation[0, 2])) for p in poses])


def plot_e3(results: dict, completed: dict, path: Path) -> Path | None:
    from vs_interfaces.contract import TOPICS

    from .history import load_recording

    got = _figure(results, "e3", 1, 10)
    if got is None:
        return None
    rows, plt, fig, axes = got
    for row, p, variants in rows:
        ax = axes[row, 0]
        target_drawn = False
        for v, r in variants:
            rec = load_recording(r["mcap"], topics={TOPICS.gt_w_T_m, TOPICS.gt_w_T_c})
            s_m, w_T_m = rec.poses(TOPICS.gt_w_T_m)
            s_c, w_T_c = rec.poses(TOPICS.gt_w_T_c)
            t0 = min(s_m[0], s_c[0])
            if not target_drawn:
                ax.plot((s_m - t0) * 1e-9, _yaw(w_T_m), color="k", lw=1.5, label="target (marker z_M)")
                target_drawn = True
            lag = rn.get(completed["summary"], (p, "e3", v, "lag_x_s"))
            color, ls = STYLE.get(v, ("k", ":"))
            ax.plot(
                (s_c - t0) * 1e-9,
                _yaw(w_T_c),
                ls,
                color=color,
                label=f"hand, {rn.VARIANT_TEXT[v]} (seed {r['seed']}); lag x {format_stat(lag)} s",
            )
        ax.set_ylabel(f"{p}: heading about z_W [deg]")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
    axes[-1, 0].set_xlabel("time [s]")
    fig.suptitle("E3: the turning target and the hand (lag by cross-correlation over the run, all seeds)")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def make_all(results: dict, out_dir: Path) -> dict[str, str | None]:
    """Every plot that the data allows; name -> path (None: not made, e.g. no MCAPs here)."""
    out_dir.mkdir(parents=True, exist_ok=True)
    completed = complete(results)
    made = {
        "e1_hand_pose.png": plot_e1(results, out_dir / "e1_hand_pose.png"),
        "e2_table3.png": plot_e2(completed, out_dir / "e2_table3.png"),
        "e3_turn.png": plot_e3(results, completed, out_dir / "e3_turn.png"),
    }
    for name, p in made.items():
        print(f"[plots] {name}: {p if p else 'not made (no runs of that experiment, or their MCAPs are not here)'}")
    return {k: (str(v) if v else None) for k, v in made.items()}
