"""``vs-run reproduce``: every experiment of the paper, for the ``paper`` and ``suite`` presets, at one commit,
then docs/results/results.json, docs/RESULTS.md, README's results table and the plots.

    vs-run reproduce [--presets paper suite] [--only e1 e2 e3 e2_T20 ...] [--seeds 1 2 3 | --quick]
                     [--jobs N | --scheduler tcp://HOST:8786] [--allow-dirty] [--set KEY=VALUE ...] [--out DIR]
                     [--dry-run] [--resume]
    vs-run reproduce --report-only        (rebuild the documents from docs/results/results.json)

(``vs-run --reproduce ...`` is the same command.)

Conditions: for each preset, E1, E2 at T = 60/40/20 s and E3, each without and with MFF (``--mff off`` /
``hand``); for ``suite`` also the best feed-forward mode (``--mff hand_target --feedforward goal_target``);
plus one still-camera run per preset (E2's start pose, a constant goal: the reference F̄ of "MFF matches the
still camera"). Every condition runs for every seed (default 1 2 3; ``--quick``: seed 1 only, and the document
says so). ``--jobs N`` runs N of them at once, each a ``vs-run`` process with its own leased ROS domain (lockstep:
the results do not depend on the load, tests/graph/test_reproduce_jobs.py shows a run records the same messages
alone and beside another); ``--scheduler tcp://HOST:8786`` runs them on a Dask distributed cluster instead
(vs_bringup/executor.py: every run is a task, its host recorded).

Provenance: a tree with uncommitted changes is refused (exit 2) unless ``--allow-dirty``, which marks the header
and every row; every run records the commit in its MCAP (vs-run's metadata) and the figures; at the end every
run's commit must equal the one the reproduction started at, or RESULTS.md is not written (exit 1, naming the
odd runs). A run that fails (a non-zero exit, no analysis written, or longer than ``--job-timeout``) is run
again up to ``--retries`` times (default 1: lockstep runs are deterministic, so a second attempt that passes records
what the first would have); the document names every retried run with its first attempt's reason, and a run that
fails every attempt leaves RESULTS.md unwritten. ``--set`` overrides reach every run (e.g. ``--set duration=3``
for a smoke test; the document then says the setup is not the paper's). A subset (``--only``, ``--presets``,
``--set``) writes its results.json and RESULTS.md into ``--out`` unless ``--results`` / ``--doc`` say otherwise:
only the whole reproduction replaces docs/results/results.json, docs/RESULTS.md and README's table.

Resuming: every finished run leaves ``job.json`` (its command, exit code, failure, wall time, failed attempts and
checksums of its recording and analysis) in its folder. ``--resume`` (a clean tree only) keeps a run whose job.json
has the same command, which passed, whose files are unchanged, and whose recording has this commit, seed and MFF;
it runs the rest (a run stopped midway has no job.json and runs again).
results.json then says which runs were kept, and the document gives no whole-set wall time (it was not one run).
"""

from __future__ import annotations

import argparse
import concurrent.futures as cf
import json
import shutil
import subprocess
import sys
import time
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path

from vs_interfaces.paper import E2_PERIODS_S
from vs_interfaces.provenance import LoadSampler, git_commit, git_state, provenance, repo_relative

from . import executor
from . import presets as presets_mod
from .executor import (  # noqa: F401 - the reproduction's runner, also as rp.<name>
    JOB_RECORD,
    JOB_TIMEOUT_S,
    RECORDED_FILES,
    check_commits,
    failure_reason_of,
    plan_resume,
    resumable,
    write_record,
)

#: The subcommand (``vs-run --reproduce`` is its alias); what results.json records as the command.
PROG = "vs-run reproduce"
DESCRIPTION = __doc__.split("\n\n")[0].replace("``", "")
REPO = Path(__file__).resolve().parent.parent
DOCS = REPO / "docs"
RESULTS_JSON = DOCS / "results" / "results.json"
DEFAULT_OUT = REPO / "runs" / "reproduce"

#: variant -> (vs-run --mff, --feedforward or None)
VARIANTS: dict[str, tuple[str, str | None]] = {
    "no_mff": ("off", None),
    "mff": ("hand", None),
    "mff_ff": ("hand_target", "goal_target"),
    "mff_target": ("hand_target", None),
    "still": ("off", None),
}
#: the variants each preset runs (the suite's best feed-forward mode only for the suite)
PRESET_VARIANTS: dict[str, tuple[str, ...]] = {
    "paper": ("no_mff", "mff"),
    "suite": ("no_mff", "mff", "mff_ff"),
    "paper_random_start": ("no_mff", "mff"),
}
#: E3's extra variants per preset: the suite's MFF with the target's motion (J_N term) and no servo feed-forward,
#: which isolates the recogniser's part of "MFF lags more" from the servo's (the E3 2 x 2 plus one)
E3_EXTRA_VARIANTS: dict[str, tuple[str, ...]] = {"suite": ("mff_target",)}
#: the presets of the reproduction (``paper_random_start`` is an isolating experiment: ``--presets
#: paper_random_start``)
DEFAULT_PRESETS: tuple[str, ...] = ("paper", "suite")
#: the experiments a preset can run, where it cannot run all (none today: every built-in scenario states its start)
PRESET_EXPERIMENTS: dict[str, tuple[str, ...]] = {}
DEFAULT_SEEDS = (1, 2, 3)
#: the still-camera reference: E2's start pose with a constant goal (the hand does not move)
STILL_DURATION_S = 20.0
#: E1's sim time in the reproduction: the paper's hand settles after about 30 s without MFF (Sec. 4.3), so a run
#: must be longer than that to tell "settles late" from "never settles" (the scenario file's 20 s is for demos)
E1_DURATION_S = 40.0


@dataclass(frozen=True)
class Condition:
    preset: str
    key: str  # e1, e2_T60, e2_T40, e2_T20, e2_still, e3
    variant: str
    scenario: str
    sets: tuple[str, ...] = ()

    def name(self, seed: int) -> str:
        return f"{self.preset}/{self.key}-{self.variant}-seed{seed}"

    def argv(self, seed: int, out: Path, extra_sets: tuple[str, ...] = ()) -> list[str]:
        """The ``vs-run`` command line of this condition for one seed."""
        mff, ff = VARIANTS[self.variant]
        cmd = ["vs-run", self.scenario, "--preset", self.preset, "--mff", mff]
        if ff:
            cmd += ["--feedforward", ff]
        for s in (f"seed={seed}", *self.sets, *extra_sets):
            cmd += ["--set", s]
        return cmd + ["--out", str(out), "--quiet"]


def _e2_sets(period: float) -> tuple[str, ...]:
    return (f"nodes.servo.params.sinusoid_period={period}", f"goal.period={period}")


def conditions(presets: list[str], only: set[str] | None = None) -> list[Condition]:
    """Every condition of the reproduction, in run order (``only``: e1, e2, e3, e2_T20, e2_still ...)."""
    out: list[Condition] = []
    for p in presets:
        if p not in PRESET_VARIANTS:
            raise ValueError(f"unknown preset {p!r} (known: {', '.join(PRESET_VARIANTS)})")
        variants, mine = PRESET_VARIANTS[p], []
        mine += [Condition(p, "e1", v, "e1_step", (f"duration={E1_DURATION_S}",)) for v in variants]
        for T in E2_PERIODS_S:
            mine += [Condition(p, f"e2_T{int(T)}", v, "e2_dynamic", _e2_sets(T)) for v in variants]
        mine.append(
            Condition(
                p,
                "e2_still",
                "still",
                "e2_dynamic",
                ("nodes.servo.params.sinusoid_amplitude=0.0", "goal.amplitude=0.0", f"duration={STILL_DURATION_S}"),
            )
        )
        mine += [Condition(p, "e3", v, "e3_moving_target") for v in (*variants, *E3_EXTRA_VARIANTS.get(p, ()))]
        allowed = PRESET_EXPERIMENTS.get(p)
        out += [c for c in mine if allowed is None or c.key.split("_")[0] in allowed]
    if only:
        out = [c for c in out if c.key in only or c.key.split("_")[0] in only]
    return out


#: Markdown files that are inputs of the document (git_state ignores *.md: results and docs that scripts write)
DOCUMENT_INPUTS = ("docs/RESULTS.template.md", "docs/DEVIATIONS.template.md")


def dirty_refusal(repo: Path = REPO) -> str | None:
    """The one-line reason to refuse a reproduction on this tree, or None when it is clean."""
    st = git_state(repo)
    if st["git_dirty"] is None:
        return f"cannot tell whether {repo} has uncommitted changes (not a git checkout?); pass --allow-dirty"
    inputs = subprocess.run(
        ["git", "status", "--porcelain", "--", *DOCUMENT_INPUTS], cwd=repo, capture_output=True, text=True
    ).stdout.strip()
    if st["git_dirty"] or inputs:
        what = (
            "uncommitted changes" if st["git_dirty"] else f"uncommitted changes of the document's templates ({inputs})"
        )
        return (
            f"the tree has {what} (commit {st['git_commit'][:10]}): commit them first, or pass "
            "--allow-dirty (every row of the results is then marked)"
        )
    return None


def expected_commit(repo: Path = REPO) -> str:
    return git_commit(repo)


@dataclass
class Job(executor.JobOutcome):
    condition: Condition
    seed: int
    out: Path
    argv: list[str]

    @property
    def name(self) -> str:
        return self.condition.name(self.seed)

    @property
    def mff(self) -> str:
        return VARIANTS[self.condition.variant][0]


def failure_reason(job: Job) -> str | None:
    """Why a finished attempt failed, or None when it did not (``executor.failure_reason_of``)."""
    return failure_reason_of(job.out, job.code, job.wall_s)


def run_jobs(
    jobs: list[Job],
    n_parallel: int,
    say=print,
    *,
    retries: int = 1,
    timeout_s: float = JOB_TIMEOUT_S,
    pool: cf.Executor | None = None,
) -> list[Job]:
    """Every job's ``vs-run`` through ``pool`` (default a local pool of ``n_parallel``): ``executor.run_jobs``."""
    return executor.run_jobs(jobs, n_parallel, say, retries=retries, timeout_s=timeout_s, pool=pool)


def run_figures(job: Job) -> dict:
    """The figures vs-run's analysis wrote for a job (run_figures.json), with the reproduction's labels."""
    path = job.out / "analysis" / "run_figures.json"
    fig = json.loads(path.read_text()) if path.exists() else {"warnings": [f"no analysis: {path} missing"]}
    fig.pop("plots", None)
    c = job.condition
    mff, ff = VARIANTS[c.variant]
    return fig | {
        "name": c.name(job.seed),
        "preset": c.preset,
        "key": c.key,
        "variant": c.variant,
        "seed": job.seed,
        "mff": mff,
        "feedforward": ff or "none",
        "command": " ".join(job.argv),
        "mcap": str(job.out / "run.mcap"),
        **executor.outcome(job),
    }


def _command(a: argparse.Namespace) -> str:
    parts = [PROG]
    if a.presets != list(DEFAULT_PRESETS):
        parts.append("--presets " + " ".join(a.presets))
    if a.only:
        parts.append("--only " + " ".join(a.only))
    if a.quick:
        parts.append("--quick")
    elif list(a.seeds) != list(DEFAULT_SEEDS):
        parts.append("--seeds " + " ".join(map(str, a.seeds)))
    if a.jobs != 1:
        parts.append(f"--jobs {a.jobs}")
    if getattr(a, "scheduler", None):
        parts.append(f"--scheduler {a.scheduler}")
    if a.allow_dirty:
        parts.append("--allow-dirty")
    if a.resume:
        parts.append("--resume")
    parts += [f"--set {s}" for s in a.set]
    # where the runs and the results went, when not the default (the command must rebuild the same files)
    out = getattr(a, "out", None)
    if out is not None and Path(out).resolve() != DEFAULT_OUT.resolve():
        parts.append(f"--out {repo_relative(out)}")
    results = getattr(a, "results", None)
    derived = RESULTS_JSON if out is None else Path(out).resolve() / "results.json"
    if results is not None and Path(results).resolve() not in (RESULTS_JSON.resolve(), derived):
        parts.append(f"--results {repo_relative(results)}")
    return " ".join(parts)


def full_plan() -> dict:
    """The default reproduction (both presets, every condition, DEFAULT_SEEDS): runs and simulated seconds."""
    from . import scenario as sc

    by_key: dict[str, float] = {}
    for c in conditions(list(DEFAULT_PRESETS)):
        sets = [x.split("=", 1) for x in c.sets]
        duration = next((float(v) for k, v in sets if k == "duration"), None) or sc.load(c.scenario)["duration"]
        by_key[c.key] = by_key.get(c.key, 0.0) + duration * len(DEFAULT_SEEDS)
    return {
        "runs": len(conditions(list(DEFAULT_PRESETS))) * len(DEFAULT_SEEDS),
        "sim_s": sum(by_key.values()),
        "sim_s_by_key": by_key,
        "seeds": list(DEFAULT_SEEDS),
    }


def report(
    results_path: Path,
    doc: Path | None = None,
    *,
    readme: bool = True,
    plots: bool = True,
    how: str = "report-only",
    repo: Path = REPO,
) -> None:
    """Plots (into results.json's folder), then RESULTS.md and README's results table from results.json (with the
    full reproduction's plan, for the document's time estimate). ``how``: reproduce (at the end of the runs) or
    report-only (a rebuild), recorded with the commit whose code writes the document."""
    from vs_analysis import paths, results_doc

    results = json.loads(results_path.read_text())
    results["plan_full"] = full_plan()
    # the commit whose code writes the document (-dirty: also uncommitted templates, which git_state ignores)
    commit = git_commit(repo)
    if not commit.endswith("-dirty") and dirty_refusal(repo):
        commit += "-dirty"
    results["document"] = {"commit": commit, "date": datetime.now(UTC).strftime("%Y-%m-%d %H:%M UTC"), "how": how}
    if results_path.resolve() == RESULTS_JSON.resolve() and results.get("schema") == 2:
        # a new reproduction replaces the documented one: per-run folders of older ones would be stale evidence
        for stale in sorted(RESULTS_JSON.parent.glob("*/run_figures.json")):
            shutil.rmtree(stale.parent)
            print(f"[reproduce] removed {stale.parent} (a per-run folder of an older reproduction)")
    results_path.write_text(json.dumps(results, indent=1, ensure_ascii=False, default=float) + "\n")
    if plots:
        from vs_analysis import results_plots

        results_plots.make_all(json.loads(results_path.read_text()), results_path.parent)
    results_doc.build(results_path, doc or paths.RESULTS_MD, paths.README if readme else None)


def add_arguments(ap: argparse.ArgumentParser) -> argparse.ArgumentParser:
    """The options of ``vs-run reproduce``, added to ``ap`` (``vs-run``'s subcommand parser, or ``main``'s own)."""
    ap.add_argument("--presets", nargs="+", default=list(DEFAULT_PRESETS), choices=presets_mod.names())
    ap.add_argument("--only", nargs="*", help="subset: e1 e2 e3, or a key (e2_T20, e2_still)")
    ap.add_argument("--seeds", nargs="+", type=int, default=list(DEFAULT_SEEDS))
    ap.add_argument("--quick", action="store_true", help="one seed per condition (no spread over seeds)")
    executor.add_run_options(ap)
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="override for every run")
    ap.add_argument("--out", type=Path, default=DEFAULT_OUT, help="runs (MCAPs, logs)")
    ap.add_argument(
        "--results",
        type=Path,
        help="where results.json goes (default docs/results/results.json for the whole reproduction, OUT/results.json "
        "for a subset: --only, --presets or --set)",
    )
    ap.add_argument(
        "--doc",
        type=Path,
        default=None,
        help="RESULTS.md to write (default docs/RESULTS.md for docs/results/results.json, else beside --results; "
        "only docs/results/results.json updates README's table)",
    )
    ap.add_argument("--no-readme", action="store_true", help="do not update README's results table")
    ap.add_argument("--report-only", action="store_true", help="rebuild the documents from --results")
    return ap


def main(argv: list[str] | None = None, repo: Path = REPO) -> int:
    """``vs-run reproduce ARGS`` as a function: ``argv`` holds only the subcommand's options."""
    ap = add_arguments(argparse.ArgumentParser(prog=PROG, description=DESCRIPTION))
    return execute(ap.parse_args(argv), ap, repo)


def execute(a: argparse.Namespace, ap: argparse.ArgumentParser, repo: Path = REPO) -> int:
    """Run the reproduction ``a`` asks for (``add_arguments``' options); ``ap`` reports a bad combination."""
    subset = bool(a.only or a.set or a.presets != list(DEFAULT_PRESETS))
    if a.results is None:
        # a subset never replaces the documented reproduction unless asked to
        a.results = (a.out.resolve() / "results.json") if subset and not a.report_only else RESULTS_JSON
    if a.results.resolve() != RESULTS_JSON.resolve():
        # other results (a subset, an isolating experiment): their document beside them, README untouched
        a.doc = a.doc or a.results.resolve().parent / "RESULTS.md"
        a.no_readme = True
    if a.report_only:
        if not a.allow_dirty and (why := dirty_refusal(repo)):
            print(f"{PROG} --report-only: {why}", file=sys.stderr)
            return 2
        report(a.results, a.doc, readme=not a.no_readme, repo=repo)
        print(f"[reproduce] rebuilt the documents from {a.results}")
        return 0
    if a.jobs < 1:
        ap.error("--jobs must be >= 1")
    if a.retries < 0 or a.job_timeout <= 0:
        ap.error("--retries must be >= 0 and --job-timeout > 0")
    seeds = [a.seeds[0]] if a.quick else list(dict.fromkeys(a.seeds))  # a seed twice would share one folder
    conds = conditions(a.presets, set(a.only) if a.only else None)
    if not conds:
        limits = "; ".join(
            f"{p} runs only {', '.join(PRESET_EXPERIMENTS[p])}" for p in a.presets if p in PRESET_EXPERIMENTS
        )
        print(
            f"{PROG}: --only {' '.join(a.only or [])} selects no condition"
            + (f" ({limits}: the experiments with a stated start pose)" if limits else ""),
            file=sys.stderr,
        )
        return 2
    out_root = a.out.resolve()
    jobs = [Job(c, s, out_root / c.preset / f"{c.key}-{c.variant}-seed{s}", []) for c in conds for s in seeds]
    for j in jobs:
        j.argv = j.condition.argv(j.seed, j.out, tuple(a.set))
    refusal = None if a.dry_run else dirty_refusal(repo)
    expected = "" if a.dry_run else expected_commit(repo)
    if (code := executor.preflight(PROG, jobs, a, refusal, expected)) is not None:
        return code
    start = provenance(repo)
    print(
        f"[reproduce] {len(jobs)} runs ({len(conds)} conditions x {len(seeds)} seed(s)"
        f"{', --quick: one seed, no spread' if a.quick else ''}), jobs {a.jobs}, commit {expected[:10]}"
        f"{' (dirty, --allow-dirty)' if a.allow_dirty and expected.endswith('-dirty') else ''}",
        flush=True,
    )
    kept, to_run, reasons = plan_resume(jobs, expected) if a.resume else ([], jobs, {})
    if a.resume:
        for j in jobs:
            print(f"[reproduce] {j.name}: " + (f"runs ({reasons[j.name]})" if j.name in reasons else "kept"))
        print(f"[reproduce] --resume: {len(kept)} of {len(jobs)} runs kept, {len(to_run)} to run", flush=True)
    t0 = time.monotonic()
    try:
        with LoadSampler() as load, executor.executor(a.scheduler, a.jobs) as (pool, where):
            print(f"[reproduce] running on the {where}", flush=True)
            done = kept + run_jobs(to_run, a.jobs, retries=a.retries, timeout_s=a.job_timeout, pool=pool)
    except executor.SchedulerError as exc:
        print(f"{PROG}: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(
            f"{PROG}: interrupted; the running vs-run processes were stopped, nothing written",
            file=sys.stderr,
        )
        return 130
    wall_total = round(time.monotonic() - t0, 1)
    runs = [run_figures(j) for j in sorted(done, key=lambda j: jobs.index(j))]
    results = {
        "schema": 2,
        "command": _command(a),
        "date": datetime.now(UTC).strftime("%Y-%m-%d %H:%M UTC"),
        "provenance": start | {"load": load.summary()},
        "expected_commit": expected,
        "allow_dirty": bool(a.allow_dirty),
        "quick": bool(a.quick),
        "seeds": seeds,
        "jobs": a.jobs,
        "scheduler": a.scheduler,
        "overrides": list(a.set),
        # the experiments a preset can run at all (the document marks the others' claims "not applicable")
        "preset_experiments": {p: list(PRESET_EXPERIMENTS[p]) for p in a.presets if p in PRESET_EXPERIMENTS},
        # a resumed set ran over several invocations: its whole wall time was not measured
        "wall_s_total": None if kept else wall_total,
        "resumed": {"kept": [j.condition.name(j.seed) for j in kept], "wall_s_this_invocation": wall_total}
        if kept
        else None,
        "runs": runs,
    }
    a.results.parent.mkdir(parents=True, exist_ok=True)
    failed = [f"{r['name']} ({r['failure']})" for r in runs if r["failure"]]
    odd = check_commits([r for r in runs if not r["failure"]], expected)
    if failed or odd:
        keep = out_root / "results.json"
        keep.write_text(json.dumps(results, indent=1, default=float) + "\n")
        if failed:
            print(f"{PROG}: {len(failed)} run(s) failed every attempt: {'; '.join(failed)}", file=sys.stderr)
        if odd:
            print(f"{PROG}: not every run has commit {expected[:10]}: {', '.join(odd)}", file=sys.stderr)
        print(f"{PROG}: RESULTS.md not written; the runs' figures are in {keep}", file=sys.stderr)
        return 1
    a.results.write_text(json.dumps(results, indent=1, default=float) + "\n")
    report(a.results, a.doc, readme=not a.no_readme, how="reproduce", repo=repo)
    print(
        f"[reproduce] {len(runs)} runs at {expected[:10]} in {wall_total:.0f} s wall (jobs {a.jobs}"
        f"{f', {len(kept)} kept from earlier' if kept else ''}); wrote "
        f"{a.results}, {a.doc or DOCS / 'RESULTS.md'}{'' if a.no_readme else ', README.md'} and the plots",
        flush=True,
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
