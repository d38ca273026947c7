"""Reproduce the paper's experiments and write ``docs/RESULTS.md`` (``vs-run --reproduce``).

Runs E1 ± MFF, E2 at T = 60/40/20 s ± MFF and E3 ± MFF through the orchestrator (lockstep, so the
numbers do not depend on this machine's load), analyses every MCAP, and writes our Table 3 next to the
paper's, the E1 settling times, the E3 lag, plots and the commands. ``--only e1`` etc. runs a subset
(the document then contains only those rows); ``--seeds 1 2`` repeats each run to show the run-to-run
spread.
"""

from __future__ import annotations

import argparse
import json
import platform
import shutil
import sys
import time
from datetime import datetime
from pathlib import Path

from vs_analysis.report import analyze_to
from vs_interfaces.paper import E1_PAPER_TEXT, E2_PERIODS_S, TABLE3

from . import scenario as sc
from .run import REPO, Run, git_commit

DOCS = REPO / "docs"


def experiments(only: set[str] | None) -> list[tuple[str, str, list[str], bool]]:
    out = []
    for mff in (False, True):
        out.append(("e1", "e1_step", [], mff))
    for T in (int(p) for p in E2_PERIODS_S):
        for mff in (False, True):
            out.append(
                (f"e2_T{T}", "e2_dynamic", [f"nodes.servo.params.sinusoid_period={T}.0", f"goal.period={T}.0"], mff)
            )
    for mff in (False, True):
        out.append(("e3", "e3_moving_target", [], mff))
    if only:
        out = [e for e in out if e[0].split("_")[0] in only or e[0] in only]
    return out


def run_one(key: str, scen: str, sets: list[str], mff: bool, seed: int, out_root: Path) -> dict:
    s = sc.load(scen, sets=sets + [f"seed={seed}"], mff=mff)
    out = out_root / f"{key}-mff{'on' if mff else 'off'}-seed{seed}"
    t0 = time.monotonic()
    code = Run(
        s,
        out,
        quiet=True,
        argv=["vs-run", scen, "--mff", "on" if mff else "off", *sum((["--set", x] for x in sets), [])],
    ).execute()
    wall = time.monotonic() - t0
    if code != 0:
        raise SystemExit(f"run {out} failed with exit code {code}; see {out / 'logs'}")
    fig = analyze_to(out / "run.mcap", out / "analysis")
    # keep the plots and figures (not the MCAPs) next to the document
    keep = DOCS / "results" / out.name
    keep.mkdir(parents=True, exist_ok=True)
    for f in (out / "analysis").glob("*"):
        if f.suffix in (".png", ".json", ".md"):
            shutil.copy(f, keep / f.name)
    fig["plots"] = [str(keep / Path(p).name) for p in fig.get("plots", [])]
    fig["wall_s"] = round(wall, 1)
    fig["key"], fig["mff"], fig["seed"] = key, mff, seed
    print(
        f"[reproduce] {key} mff={'on' if mff else 'off'} seed={seed}: F̄={fig['fitness_mean']:.4f} "
        f"settling {fig['settling']['position_s']} / {fig['settling']['orientation_s']} s, wall {wall:.0f} s",
        flush=True,
    )
    return fig


def _fmt(v, nd=3):
    return "—" if v is None else (f"{v:.{nd}f}" if isinstance(v, float) else str(v))


def _spread(figs: list[dict], path: list[str]) -> str:
    vals = []
    for f in figs:
        cur = f
        for p in path:
            cur = cur.get(p) if isinstance(cur, dict) else None
        if isinstance(cur, (int, float)):
            vals.append(float(cur))
    if len(vals) < 2:
        return ""
    return f" (±{(max(vals) - min(vals)) / 2:.3g})"


def write_results(results: dict, path: Path, cmd: str) -> None:
    lines = [
        "# Reproduction of the paper's experiments",
        "",
        f"Produced by `{cmd}` on {results.get('date', '?')}, commit `{results.get('commit', '?')}`, "
        f"on this machine: {platform.processor() or platform.machine()}, {__import__('os').cpu_count()} cores, "
        f"Python {platform.python_version()}. All runs in lockstep (results independent of machine load).",
        "",
    ]
    by = {}
    for f in results["runs"]:
        by.setdefault((f["key"], f["mff"]), []).append(f)
    if any(k[0] == "e1" for k in by):
        lines += [
            "## E1 — step response (still target, constant goal)",
            "",
            f"Paper: {E1_PAPER_TEXT}.",
            "",
            "| MFF | settling position [s] | settling orientation [s] | F̄ | final Δ x, y, z [mm] | RMS x, y, z [mm] |",
            "|---|---|---|---|---|---|",
        ]
        for mff in (False, True):
            for f in by.get(("e1", mff), []):
                he = f["hand_error"]
                lines.append(
                    f"| {'on' if mff else 'off'} (seed {f['seed']}) | {_fmt(f['settling']['position_s'], 2)} | "
                    f"{_fmt(f['settling']['orientation_s'], 2)} | {f['fitness_mean']:.4f} | "
                    f"{he['final']['x']:.1f}, {he['final']['y']:.1f}, {he['final']['z']:.1f} | "
                    f"{he['rms_whole']['x']:.1f}, {he['rms_whole']['y']:.1f}, {he['rms_whole']['z']:.1f} |"
                )
        lines.append("")
    if any(k[0].startswith("e2") for k in by):
        lines += [
            "## E2 — Table 3 (time-varying goal, Eq. 19): ours next to the paper's",
            "",
            "RMS of ᴱ⁰Δψ over the whole run (Eq. 16–18); x, y, z in mm.",
            "",
            "| condition | source | F̄ | x | y | z | ε1 | ε2 | ε3 |",
            "|---|---|---|---|---|---|---|---|---|",
        ]
        for T in (int(p) for p in E2_PERIODS_S):
            for mff in (False, True):
                cond = f"T={T} s, {'MFF' if mff else 'no MFF'}"
                p = TABLE3[(T, mff)]
                lines.append(
                    f"| {cond} | paper | {p[0]:.4f} | {p[1]:.2f} | {p[2]:.2f} | {p[3]:.2f} | "
                    f"{p[4]:.3f} | {p[5]:.3f} | {p[6]:.3f} |"
                )
                figs = by.get((f"e2_T{T}", mff), [])
                if figs:
                    f = figs[0]
                    r = f["hand_error"]["rms_whole"]
                    lines.append(
                        f"| {cond} | ours | {f['fitness_mean']:.4f}{_spread(figs, ['fitness_mean'])} | "
                        f"{r['x']:.2f}{_spread(figs, ['hand_error', 'rms_whole', 'x'])} | "
                        f"{r['y']:.2f} | {r['z']:.2f} | {r['eps1']:.4f} | {r['eps2']:.4f} | {r['eps3']:.4f} |"
                    )
        lines.append("")
    if any(k[0] == "e3" for k in by):
        lines += [
            "## E3 — moving target (robot turning, Eq. 21)",
            "",
            "| MFF | F̄ | RMS x, y, z [mm] | RMS ε1, ε2, ε3 | lag of the hand behind the target [s] |",
            "|---|---|---|---|---|",
        ]
        for mff in (False, True):
            for f in by.get(("e3", mff), []):
                r = f["hand_error"]["rms_whole"]
                lines.append(
                    f"| {'on' if mff else 'off'} | {f['fitness_mean']:.4f} | {r['x']:.1f}, {r['y']:.1f}, "
                    f"{r['z']:.1f} | {r['eps1']:.4f}, {r['eps2']:.4f}, {r['eps3']:.4f} | "
                    f"{f.get('tracking_lag_s')} |"
                )
        lines.append("")
    lines += [
        "## Runs",
        "",
        "| run | wall [s] | RTF | recognition error median [mm / deg] | plots |",
        "|---|---|---|---|---|",
    ]
    for f in results["runs"]:
        rec = f.get("recognition", {})
        re_ = (
            f"{rec['position_error_mm']['median']:.1f} / {rec['orientation_error_deg']['median']:.2f}"
            if "position_error_mm" in rec
            else "—"
        )
        plots = ", ".join(
            f"[{Path(p).stem.split('_', 1)[-1]}]({Path(p).relative_to(path.parent)})"
            for p in f.get("plots", [])
            if Path(p).is_relative_to(path.parent)
        )
        lines.append(
            f"| {f['key']} mff {'on' if f['mff'] else 'off'} seed {f['seed']} | {f['wall_s']} | "
            f"{f['timing'].get('real_time_factor')} | {re_} | {plots} |"
        )
    for extra in ("results_discussion.md", "performance.md"):  # hand-written parts, kept beside the tables
        if (DOCS / extra).exists():
            lines += ["", (DOCS / extra).read_text().rstrip()]
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("\n".join(lines) + "\n")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="vs-run --reproduce", description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", type=Path, default=REPO / "runs" / "reproduce", help="runs (MCAPs, logs)")
    ap.add_argument("--only", nargs="*", help="subset: e1 e2 e3 (or e2_T60 ...)")
    ap.add_argument("--seeds", nargs="*", type=int, default=[1])
    ap.add_argument("--doc", type=Path, default=DOCS / "RESULTS.md")
    ap.add_argument(
        "--report-only",
        action="store_true",
        help="rewrite the document from docs/results/results.json (the last reproduction) without running",
    )
    a = ap.parse_args(argv)
    if a.report_only:
        saved = json.loads((DOCS / "results" / "results.json").read_text())
        write_results(saved, a.doc, saved.get("command", "vs-run --reproduce"))
        print(f"[reproduce] rewrote {a.doc} from {DOCS / 'results' / 'results.json'}")
        return 0
    runs = []
    for key, scen, sets, mff in experiments(set(a.only) if a.only else None):
        for seed in a.seeds:
            runs.append(run_one(key, scen, sets, mff, seed, a.out.resolve()))
    cmd = (
        "vs-run --reproduce"
        + (f" --only {' '.join(a.only)}" if a.only else "")
        + (f" --seeds {' '.join(map(str, a.seeds))}" if a.seeds != [1] else "")
    )
    results = {"runs": runs, "command": cmd, "commit": git_commit(), "date": datetime.now().strftime("%Y-%m-%d %H:%M")}
    a.out.mkdir(parents=True, exist_ok=True)
    (DOCS / "results").mkdir(parents=True, exist_ok=True)
    (DOCS / "results" / "results.json").write_text(json.dumps(results, indent=1, default=float))
    write_results(results, a.doc, cmd)
    print(f"[reproduce] wrote {a.doc} and {DOCS / 'results' / 'results.json'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
