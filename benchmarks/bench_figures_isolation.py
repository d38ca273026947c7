"""Does a change leave the recorded experiments as they were, except where the renderer's geometry explains it?

E1 (MFF on), E2 and E3, lockstep, the scenario's seed, each run three ways:

* A: the baseline commit (``--base``, default 0807c2f, the commit before issue #27's work);
* B: the baseline with only the new ball and rod geometry (``--patch``,
  benchmarks/data/render_geometry_on_0807c2f.patch: geodesic-sphere balls and faceted rods, nothing else);
* C: this tree.

B against C, message by message (``scripts/compare_recordings.py``): identical means every change but the
geometry (the plumbing, the overlapped lockstep schedule, the camera's and the GA's speed-ups) records the same
experiment. A against B, the analysis figures (all three recordings analysed by this tree's vs-analyze, timing
figures left out): what the geometry changes, and by how much.

    .venv/bin/python benchmarks/bench_figures_isolation.py      # -> benchmarks/results/figures_isolation.json

The runs are kept under build/figures-isolation/ and a finished one is not run again (``--fresh`` removes them);
the baseline checkouts under build/ (``make setup`` in each, once). Lockstep: the figures do not depend on the
machine's load. The headline figures go into docs/performance.md's <!-- figures_isolation:begin/end --> block.
"""

from __future__ import annotations

import argparse
import importlib.util
import os
import shutil
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

from bench_goals import baseline_checkout  # noqa: E402

from vs_interfaces.provenance import provenance_line, read_result, replace_block, write_result  # noqa: E402

RESULT = ROOT / "benchmarks" / "results" / "figures_isolation.json"
DOC = ROOT / "docs" / "performance.md"
PATCH = ROOT / "benchmarks" / "data" / "render_geometry_on_0807c2f.patch"
WORK = ROOT / "build" / "figures-isolation"
#: (scenario, extra vs-run arguments)
SCENARIOS = [("e1_step", ["--mff", "on"]), ("e2_dynamic", []), ("e3_moving_target", [])]
#: a loaded machine may answer a frame late: lockstep waits (the figures stay the same)
RUN_SET = ["--set", "nodes.sim.params.lockstep_timeout=60"]
HEADLINE = [
    "fitness_mean",
    "recognition.position_error_mm.median",
    "recognition.position_error_mm.p95",
    "recognition.orientation_error_deg.median",
    "hand_error.rms_whole.x",
    "hand_error.rms_steady.x",
    "settling.all_s",
]


def _clean_env() -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if k not in ("_ROS_WHEELS_BOOTSTRAP_COMPLETE", "LD_LIBRARY_PATH")}
    env.pop("VIRTUAL_ENV", None)
    return env


def patched_checkout(base: str, patch: Path) -> Path:
    """A worktree of ``base`` with ``patch`` applied and its own .venv (made once)."""
    where = ROOT / "build" / f"baseline-{base}-{patch.stem}"
    if not (where / ".venv" / ".stamp-pkg").exists():
        if not where.exists():
            subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach", str(where), base], check=True)
            subprocess.run(["git", "-C", str(where), "apply", str(patch)], check=True)
        subprocess.run(["make", "setup"], cwd=where, check=True, env=_clean_env())
    return where


def run(checkout: Path, scenario: str, extra: list[str], out: Path) -> Path:
    """vs-run of ``scenario`` with ``checkout``'s own vs-run (kept when it finished before)."""
    mcap = out / "run.mcap"
    if (out / "finished").exists():
        return mcap
    shutil.rmtree(out, ignore_errors=True)
    out.parent.mkdir(parents=True, exist_ok=True)
    cmd = [str(checkout / ".venv/bin/vs-run"), scenario, *extra, *RUN_SET, "--out", str(out), "--quiet"]
    with open(out.parent / f"{out.name}.log", "w") as log:
        subprocess.run(cmd, check=True, env=_clean_env(), stdout=log, stderr=subprocess.STDOUT)
    (out / "finished").write_text(" ".join(cmd) + "\n")
    return mcap


def flat(d, prefix: str = "") -> dict[str, float]:
    """The numeric leaves of a figures dict, by dotted name."""
    out: dict[str, float] = {}
    if isinstance(d, dict):
        for k, v in d.items():
            out.update(flat(v, f"{prefix}{k}."))
    elif isinstance(d, (int, float)) and not isinstance(d, bool):
        out[prefix[:-1]] = float(d)
    return out


def figures(mcap: Path) -> dict[str, float]:
    """This tree's analysis figures of one recording, timing figures left out (wall-clock driven)."""
    from vs_analysis.history import load_recording
    from vs_analysis.report import compute_figures

    return {k: v for k, v in flat(compute_figures(load_recording(mcap))).items() if not k.startswith("timing.")}


def compare_messages(a: Path, b: Path) -> dict:
    spec = importlib.util.spec_from_file_location("compare_recordings", ROOT / "scripts" / "compare_recordings.py")
    assert spec is not None and spec.loader is not None
    cr = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(cr)
    report = cr.compare(cr.content(str(a)), cr.content(str(b)))
    identical = all(r["differ"] == 0 and r["common"] > 0 for r in report.values())
    return {"identical_on_common_frames": identical, "topics": report}


def measure(base: str, patch: Path) -> dict:
    trees = {"A": baseline_checkout(base), "B": patched_checkout(base, patch), "C": ROOT}
    out: dict = {"base": base, "patch": str(patch.relative_to(ROOT)), "scenarios": {}}
    for scenario, extra in SCENARIOS:
        mcaps = {cfg: run(tree, scenario, extra, WORK / cfg / scenario) for cfg, tree in trees.items()}
        fig = {cfg: figures(m) for cfg, m in mcaps.items()}
        names = [k for k in fig["C"] if k in fig["A"] and k in fig["B"]]
        geometry = {k: {"A": fig["A"][k], "B": fig["B"][k]} for k in names if fig["A"][k] != fig["B"][k]}
        rest = {k: {"B": fig["B"][k], "C": fig["C"][k]} for k in names if fig["B"][k] != fig["C"][k]}
        out["scenarios"][scenario] = {
            "b_vs_c_messages": compare_messages(mcaps["B"], mcaps["C"]),
            "figures_compared": len(names),
            "b_vs_c_figures_differ": rest,
            "a_vs_b_figures_differ": geometry,
            "headline": {k: {c: fig[c].get(k) for c in "ABC"} for k in HEADLINE},
        }
    return out


def docs_block(doc: dict) -> str:
    f = doc["figures"]
    lines = [
        f"E1 (MFF), E2, E3 in lockstep at one seed: A = {f['base']}, B = A with only the new ball and rod geometry, "
        "C = this tree (`benchmarks/bench_figures_isolation.py`).",
        "",
        "| scenario | B vs C, every message | B vs C, figures that differ | A vs B, figures that differ |",
        "|---|---|---|---|",
    ]
    for sc, r in f["scenarios"].items():
        same = "identical" if r["b_vs_c_messages"]["identical_on_common_frames"] else "**differ**"
        n = r["figures_compared"]
        lines.append(
            f"| {sc} | {same} | {len(r['b_vs_c_figures_differ'])} of {n} | {len(r['a_vs_b_figures_differ'])} of {n} |"
        )
    lines += ["", "What the geometry changes (A → B = C):", "", "| figure | " + " | ".join(f["scenarios"]) + " |"]
    lines.append("|---|" + "---|" * len(f["scenarios"]))
    for k in HEADLINE:
        cells = []
        for r in f["scenarios"].values():
            h = r["headline"][k]
            cells.append("–" if h["A"] is None else f"{h['A']:.4g} → {h['B']:.4g}")
        lines.append(f"| {k} | " + " | ".join(cells) + " |")
    lines += ["", f"_{provenance_line(doc)}._"]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--base", default="0807c2f", help="the baseline commit (A, and B's base)")
    ap.add_argument("--patch", type=Path, default=PATCH, help="the change B applies to the baseline")
    ap.add_argument("--out", type=Path, default=RESULT)
    ap.add_argument("--fresh", action="store_true", help="run everything again (removes build/figures-isolation)")
    ap.add_argument("--docs-only", action="store_true", help="only rewrite the docs block from --out")
    ap.add_argument("--no-docs", action="store_true")
    args = ap.parse_args(argv)
    if not args.docs_only:
        if args.fresh:
            shutil.rmtree(WORK, ignore_errors=True)
        write_result(args.out, measure(args.base, args.patch.resolve()), command=sys.argv)
    doc = read_result(args.out)
    if not args.no_docs:
        replace_block(DOC, "figures_isolation", docs_block(doc))
    for sc, r in doc["figures"]["scenarios"].items():
        print(
            f"{sc}: B vs C messages {'identical' if r['b_vs_c_messages']['identical_on_common_frames'] else 'DIFFER'},"
            f" figures differ B/C {len(r['b_vs_c_figures_differ'])}, A/B {len(r['a_vs_b_figures_differ'])}"
            f" of {r['figures_compared']}"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
