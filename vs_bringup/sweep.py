"""``vs-run sweep SWEEP.yaml``: a grid of scenario overrides × seeds, every run a task of the local pool or of a
Dask distributed cluster (vs_bringup/executor.py), then one results file and a table over the seeds.

    vs-run sweep SWEEP.yaml [--seeds 1 2 3] [--jobs N | --scheduler tcp://HOST:8786] [--out DIR] [--resume]
                            [--retries 1] [--job-timeout S] [--allow-dirty] [--dry-run]

(``vs-run --sweep SWEEP.yaml ...`` is the same command.) A sweep file::

    name: population            # the folder under --out (default runs/sweeps) and the results' title
    scenario: e1_step           # a built-in scenario or a YAML file
    preset: suite               # vs-run --preset (optional); likewise mff, feedforward: one value or a list
    mff: [off, hand]            # a list is an axis of the grid
    set: {duration: 10}         # --set overrides of every run
    grid:                       # --set KEY: [values]: every combination is a condition
      nodes.recognition.params.population: [50, 100]
      nodes.servo.params.k_vp,nodes.servo.params.k_vo: [0.0, 0.2]   # keys joined by ',': one axis, set together
    seeds: [1, 2, 3]            # every condition for every seed (--seeds overrides)
    report: [fitness_mean, settling.all_s, hand_error.rms_whole.x]   # figures of the table (default below)

Writes ``OUT/NAME/<condition>-seed<N>/`` (each run's folder, with its job.json for ``--resume``),
``OUT/NAME/sweep.json`` (the sweep, provenance, every run's figures, host and attempts) and ``OUT/NAME/summary.md``
(per condition, each report figure as mean ± std and its 95 % confidence interval over the seeds). Every run's
commit must be the client's (a worker with another install is named), else exit 1.
"""

from __future__ import annotations

import argparse
import itertools
import json
import re
import sys
import time
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import yaml

from vs_interfaces.provenance import LoadSampler, git_commit, provenance

from . import executor
from .reproduce import dirty_refusal

PROG = "vs-run sweep"
DESCRIPTION = __doc__.split("\n\n")[0].replace("``", "")
REPO = Path(__file__).resolve().parent.parent
DEFAULT_OUT = REPO / "runs" / "sweeps"
#: the vs-run options a sweep file can set or sweep (the rest are --set keys)
OPTIONS = ("preset", "mff", "feedforward")
DEFAULT_REPORT = (
    "fitness_mean",
    "estimates.invalid_fraction",
    "settling.all_s",
    "hand_error.rms_whole.x",
    "hand_error.rms_whole.y",
    "hand_error.rms_whole.z",
)
KNOWN_KEYS = {"name", "scenario", "set", "grid", "seeds", "report", *OPTIONS}


class SweepError(ValueError):
    """A sweep file that cannot be run (the message says which key and why)."""


@dataclass(frozen=True)
class Sweep:
    name: str
    scenario: str
    fixed: dict[str, Any]  # vs-run options (preset, mff, feedforward) of every run
    sets: dict[str, Any]  # --set of every run
    axes: dict[str, list[Any]]  # the grid: an option or a --set key -> its values
    seeds: tuple[int, ...]
    report: tuple[str, ...]

    def conditions(self) -> list[dict[str, Any]]:
        """Every combination of the axes, in the file's order (one empty condition without a grid)."""
        keys = list(self.axes)
        return [dict(zip(keys, values, strict=True)) for values in itertools.product(*self.axes.values())]


def _scalar(v: Any) -> str:
    return "true" if v is True else "false" if v is False else str(v)


def _option(v: Any) -> Any:
    return "off" if v is False else "on" if v is True else v


def load_sweep(path: str | Path) -> Sweep:
    """Read and check a sweep file (``SweepError`` names what is wrong)."""
    path = Path(path)
    try:
        doc = yaml.safe_load(path.read_text())
    except OSError as exc:
        raise SweepError(f"cannot read {path}: {exc.strerror}") from None
    except yaml.YAMLError as exc:
        raise SweepError(f"{path} is not YAML: {exc}") from None
    if not isinstance(doc, dict):
        raise SweepError(f"{path}: a sweep is a mapping (name, scenario, set, grid, seeds ...)")
    unknown = sorted(set(doc) - KNOWN_KEYS)
    if unknown:
        raise SweepError(f"{path}: unknown key(s) {', '.join(unknown)} (known: {', '.join(sorted(KNOWN_KEYS))})")
    if not isinstance(doc.get("scenario"), str):
        raise SweepError(f"{path}: 'scenario' (a built-in name or a YAML file) is required")
    axes: dict[str, list[Any]] = {}
    fixed: dict[str, Any] = {}
    for opt in OPTIONS:
        v = doc.get(opt)
        # YAML 1.1 reads off / on as booleans: the vs-run options mean the words
        v = [_option(x) for x in v] if isinstance(v, list) else _option(v)
        if isinstance(v, list):
            axes[opt] = v
        elif v is not None:
            fixed[opt] = v
    grid = doc.get("grid") or {}
    sets = doc.get("set") or {}
    if not isinstance(grid, dict) or not isinstance(sets, dict):
        raise SweepError(f"{path}: 'grid' and 'set' are mappings of --set KEY to values")
    for k, v in grid.items():
        if set(set_keys(str(k))) & set(OPTIONS):
            raise SweepError(f"{path}: grid key {k!r} is a vs-run option: give it as '{k}: [values]' at the top")
        if not isinstance(v, list) or not v:
            raise SweepError(f"{path}: grid.{k} must be a non-empty list of values")
        axes[str(k)] = v
    for k, v in axes.items():
        if len(set(map(_scalar, v))) != len(v):
            raise SweepError(f"{path}: {k} lists a value twice")
    keys = [k for a in axes if a not in OPTIONS for k in set_keys(a)]
    twice = sorted({k for k in keys if keys.count(k) > 1})
    if twice:
        raise SweepError(f"{path}: {', '.join(twice)} on two axes of the grid")
    both = sorted(set(keys) & set(sets))
    if both:
        raise SweepError(f"{path}: {', '.join(both)} both in 'set' and in the grid")
    seeds = doc.get("seeds", [1])
    if not isinstance(seeds, list) or not seeds or not all(isinstance(s, int) for s in seeds):
        raise SweepError(f"{path}: 'seeds' must be a non-empty list of integers")
    report = doc.get("report", list(DEFAULT_REPORT))
    if not isinstance(report, list) or not all(isinstance(r, str) for r in report):
        raise SweepError(f"{path}: 'report' must be a list of figure paths (e.g. settling.all_s)")
    name = str(doc.get("name") or path.stem)
    if not re.fullmatch(r"[A-Za-z0-9_.-]+", name):
        raise SweepError(f"{path}: name {name!r}: letters, digits, '_', '.', '-' only (it names a folder)")
    return Sweep(name, doc["scenario"], fixed, dict(sets), axes, tuple(dict.fromkeys(seeds)), tuple(report))


def set_keys(axis: str) -> list[str]:
    """The --set keys an axis sets: ``a,b`` sets both to each of its values."""
    return [k.strip() for k in axis.split(",")]


def labels(axes: dict[str, list[Any]]) -> dict[str, str]:
    """A short label per axis: the key's last part (``population``; ``k_vp+k_vo`` for keys set together, which a
    folder name spells ``k_vp-k_vo``), the whole key where two would clash."""
    short = {k: "+".join(part.rsplit(".", 1)[-1] for part in set_keys(k)) for k in axes}
    counts: dict[str, int] = {}
    for v in short.values():
        counts[v] = counts.get(v, 0) + 1
    return {k: (s if counts[s] == 1 else k) for k, s in short.items()}


def condition_name(cond: dict[str, Any], label: dict[str, str]) -> str:
    """``population-50_mff-hand`` (``base`` without a grid), safe as a folder name."""
    if not cond:
        return "base"
    raw = "_".join(f"{label[k]}-{_scalar(v)}" for k, v in cond.items())
    return re.sub(r"[^A-Za-z0-9_.=-]+", "-", raw)


def argv_for(sw: Sweep, cond: dict[str, Any], seed: int, out: Path) -> list[str]:
    """The ``vs-run`` command line of one condition and seed."""
    opts = sw.fixed | {k: v for k, v in cond.items() if k in OPTIONS}
    cmd = ["vs-run", sw.scenario]
    for opt in OPTIONS:
        if opt in opts:
            cmd += [f"--{opt}", _scalar(opts[opt])]
    sets = [f"seed={seed}"] + [f"{k}={_scalar(v)}" for k, v in sw.sets.items()]
    sets += [f"{key}={_scalar(v)}" for k, v in cond.items() if k not in OPTIONS for key in set_keys(k)]
    for s in sets:
        cmd += ["--set", s]
    return cmd + ["--out", str(out), "--quiet"]


@dataclass
class SweepJob(executor.JobOutcome):
    condition: str
    axes: dict[str, Any]
    seed: int
    out: Path
    argv: list[str]
    mff_value: str

    @property
    def name(self) -> str:
        return f"{self.condition}-seed{self.seed}"

    @property
    def mff(self) -> str:
        return self.mff_value


def plan(sw: Sweep, out_root: Path) -> list[SweepJob]:
    """Every run of the sweep: conditions × seeds, in order."""
    from . import scenario as sc

    label = labels(sw.axes)
    jobs = []
    for cond in sw.conditions():
        opts = sw.fixed | {k: v for k, v in cond.items() if k in OPTIONS}
        mff = str(sc.load(sw.scenario, mff=opts.get("mff"), preset=opts.get("preset"))["mff"])
        for seed in sw.seeds:
            name = condition_name(cond, label)
            out = out_root / f"{name}-seed{seed}"
            jobs.append(SweepJob(name, cond, seed, out, argv_for(sw, cond, seed, out), mff))
    return jobs


def figure(fig: dict, path: str) -> float | None:
    """``vs_analysis.runs.figure_at``: ``fig`` at a dotted ``path`` as a finite number (imported on use, as
    summary_stat's statistics: vs-run's start-up does not load the analysis)."""
    from vs_analysis.runs import figure_at

    return figure_at(fig, path)


def summary_stat(values: list[float | None]) -> dict[str, Any]:
    """``vs_analysis.statistics.stat`` of one figure over the seeds: n, missing, mean, sample std and the 95 %
    confidence interval of the mean (Student's t)."""
    from vs_analysis.statistics import stat

    return stat(values, 6)


def _fmt(x: float | None) -> str:
    if x is None:
        return "—"
    return f"{x:.4f}" if abs(x) < 10 else f"{x:.2f}"


def summary_table(sw: Sweep, runs: list[dict]) -> str:
    """Per condition, each report figure as ``mean ± std [CI low, high] (n)`` over the seeds."""
    head = ["condition", "runs", *sw.report]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    by: dict[str, list[dict]] = {}
    for r in runs:
        by.setdefault(r["condition"], []).append(r)
    for cond, rs in by.items():
        cells = [cond, str(len(rs))]
        for key in sw.report:
            st = summary_stat([figure(r, key) for r in rs])
            if st["mean"] is None:
                cells.append("—")
                continue
            cell = _fmt(st["mean"])
            if st["std"] is not None:
                cell += f" ± {_fmt(st['std'])} [{_fmt(st['ci95'][0])}, {_fmt(st['ci95'][1])}]"
            if st["missing"]:
                cell += f" ({st['missing']} without)"
            cells.append(cell)
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def run_record(j: SweepJob) -> dict:
    """One run's entry of sweep.json: its figures (analysis/run_figures.json), condition, host and attempts."""
    path = j.out / "analysis" / "run_figures.json"
    fig = json.loads(path.read_text()) if path.exists() else {"warnings": [f"no analysis: {path} missing"]}
    fig.pop("plots", None)
    return fig | {
        "name": j.name,
        "condition": j.condition,
        "axes": j.axes,
        "seed": j.seed,
        "command": " ".join(j.argv),
        "mcap": str(j.out / "run.mcap"),
        "started_unix": j.t0,
        **executor.outcome(j),
    }


def _command(a: argparse.Namespace) -> str:
    """The command line that runs this sweep again."""
    parts = [PROG, str(a.sweep)]
    if a.seeds:
        parts.append("--seeds " + " ".join(map(str, a.seeds)))
    parts += [f"--jobs {a.jobs}"] if a.jobs != 1 else []
    parts += [f"--scheduler {a.scheduler}"] if a.scheduler else []
    parts += [f"--out {a.out}"] if Path(a.out).resolve() != DEFAULT_OUT.resolve() else []
    parts += ["--allow-dirty"] if a.allow_dirty else []
    parts += ["--resume"] if a.resume else []
    return " ".join(parts)


def add_arguments(ap: argparse.ArgumentParser) -> argparse.ArgumentParser:
    ap.add_argument("sweep", type=Path, help="the sweep file (YAML: scenario, set, grid, seeds, report)")
    ap.add_argument("--seeds", nargs="+", type=int, help="instead of the file's seeds")
    ap.add_argument("--out", type=Path, default=DEFAULT_OUT, help="where NAME/ goes (default runs/sweeps)")
    return executor.add_run_options(ap)


def main(argv: list[str] | None = None, repo: Path = REPO) -> int:
    ap = add_arguments(argparse.ArgumentParser(prog=PROG, description=DESCRIPTION))
    return execute(ap.parse_args(argv), ap, repo)


def execute(a: argparse.Namespace, ap: argparse.ArgumentParser, repo: Path = REPO) -> int:
    if a.jobs < 1 or a.retries < 0 or a.job_timeout <= 0:
        ap.error("--jobs must be >= 1, --retries >= 0 and --job-timeout > 0")
    try:
        sw = load_sweep(a.sweep)
    except SweepError as exc:
        print(f"{PROG}: {exc}", file=sys.stderr)
        return 2
    if a.seeds:
        sw = Sweep(sw.name, sw.scenario, sw.fixed, sw.sets, sw.axes, tuple(dict.fromkeys(a.seeds)), sw.report)
    root = a.out.resolve() / sw.name
    jobs = plan(sw, root)
    refusal = None if a.dry_run else dirty_refusal(repo)
    expected = "" if a.dry_run else git_commit(repo)
    if (code := executor.preflight(PROG, jobs, a, refusal, expected)) is not None:
        return code
    start = provenance(repo)
    kept, to_run, reasons = executor.plan_resume(jobs, expected) if a.resume else ([], jobs, {})
    print(
        f"[sweep] {sw.name}: {len(jobs)} runs ({len(sw.conditions())} conditions x {len(sw.seeds)} seed(s)), "
        f"commit {expected[:10]}" + (f"; --resume: {len(kept)} kept, {len(to_run)} to run" if a.resume else ""),
        flush=True,
    )
    for j in to_run:
        if j.name in reasons and a.resume:
            print(f"[sweep] {j.name}: runs ({reasons[j.name]})")
    t0 = time.monotonic()
    try:
        with LoadSampler() as load, executor.executor(a.scheduler, a.jobs) as (pool, where):
            print(f"[sweep] running on the {where}", flush=True)
            done = kept + executor.run_jobs(
                to_run, a.jobs, retries=a.retries, timeout_s=a.job_timeout, pool=pool, tag="sweep"
            )
    except executor.SchedulerError as exc:
        print(f"{PROG}: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"{PROG}: interrupted; the local vs-run processes were stopped, nothing written", file=sys.stderr)
        return 130
    runs = [run_record(j) for j in sorted(done, key=jobs.index)]
    doc = {
        "schema": 1,
        "sweep": {"file": str(a.sweep), "name": sw.name, "scenario": sw.scenario, "fixed": sw.fixed,
                  "set": sw.sets, "grid": sw.axes, "seeds": list(sw.seeds), "report": list(sw.report)},
        "command": _command(a),
        "date": datetime.now(UTC).strftime("%Y-%m-%d %H:%M UTC"),
        "provenance": start | {"load": load.summary()},
        "expected_commit": expected,
        "executor": where,
        "jobs": a.jobs,
        "scheduler": a.scheduler,
        "wall_s_total": None if kept else round(time.monotonic() - t0, 1),
        "kept": [j.name for j in kept],
        "hosts": sorted({(r["host"] or {}).get("hostname", "?") for r in runs}),
        "runs": runs,
    }  # fmt: skip
    root.mkdir(parents=True, exist_ok=True)
    (root / "sweep.json").write_text(json.dumps(doc, indent=1, default=float) + "\n")
    table = summary_table(sw, [r for r in runs if not r["failure"]])
    (root / "summary.md").write_text(
        f"# Sweep {sw.name}\n\n{len(runs)} runs of `{sw.scenario}` at {expected[:10]} on {where} "
        f"({', '.join(doc['hosts'])}); mean ± std [95 % CI] over the seeds {', '.join(map(str, sw.seeds))}.\n\n"
        f"{table}\n"
    )
    print(table)
    failed = [f"{r['name']} ({r['failure']})" for r in runs if r["failure"]]
    odd = executor.check_commits([r for r in runs if not r["failure"]], expected)
    if failed:
        print(f"{PROG}: {len(failed)} run(s) failed every attempt: {'; '.join(failed)}", file=sys.stderr)
    if odd:
        print(f"{PROG}: not every run has commit {expected[:10]}: {', '.join(odd)}", file=sys.stderr)
    print(f"[sweep] wrote {root / 'sweep.json'} and {root / 'summary.md'}", flush=True)
    return 1 if failed or odd else 0


if __name__ == "__main__":
    sys.exit(main())
