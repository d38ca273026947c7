"""Runs of ``vs-run`` as tasks of a ``concurrent.futures`` executor: a local pool (``--jobs N`` runs at once on
this host, the default) or a Dask distributed cluster (``--scheduler tcp://HOST:8786``). ``vs-run reproduce``
and ``vs-run sweep`` submit every run through it.

One run is one task, ``run_one``: on whichever host executes it, it starts that host's ``vs-run`` (the one beside
its Python), waits for it (SIGINT after the timeout, then SIGKILL), and returns the exit code, the wall time, the
host and worker it ran on, the checksums of the run's files and the small ones themselves (the log and the
analysis' figures). So results come back from a worker whose disk the client cannot see; the MCAP stays on that
worker, at the same path (``--out`` on a shared filesystem makes every file visible to the client).

The client (``run_jobs``) keeps what does not belong to a worker: a run that failed runs again, up to
``retries`` times, its first attempts' logs kept beside its folder; every finished run leaves ``job.json``
(its command, exit code, failure, wall time, host, failed attempts, checksums), which ``plan_resume`` reads to keep
it. A Dask worker that dies mid-run (its ``vs-run`` dies with it: parent-death signal) makes the scheduler run the
task again on another worker; the run's ``attempt.json`` tells the new attempt, which records the interrupted one
(``interrupted_attempts``).

On the local pool a thread per slot supervises its ``vs-run`` process (the work is in that process, not in the
thread); Ctrl-C stops the running ones. On Dask, Ctrl-C cancels the queued runs; the running ones end on their
workers.
"""

from __future__ import annotations

import argparse
import concurrent.futures as cf
import hashlib
import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import threading
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import Any, Protocol

from vs_interfaces.provenance import cpu_model

from . import pdeathsig

REPO = Path(__file__).resolve().parent.parent
#: wall seconds one vs-run may take before it is stopped and counted as failed (the longest, E2 at T = 60 s,
#: takes a few minutes beside another run here)
JOB_TIMEOUT_S = 1800.0
#: a finished run's record in its folder (what --resume reads)
JOB_RECORD = "job.json"
#: a started attempt's record in its folder (a later attempt that finds it unfinished records it as interrupted)
ATTEMPT_RECORD = "attempt.json"
#: the files of a run whose checksums job.json keeps (a folder changed after the run finished is not kept)
RECORDED_FILES = ("run.mcap", "analysis/run_figures.json")
#: the files a task sends back to the client (small: the MCAP and the plots stay where the run ran)
RETURNED_FILES = ("vs-run.log", "analysis/run_figures.json")
#: the log a task returns is cut to its last this many characters
LOG_LIMIT = 1_000_000


#: seconds to reach a Dask scheduler before giving up
CONNECT_TIMEOUT_S = 20.0


class SchedulerError(RuntimeError):
    """The Dask scheduler named by ``--scheduler`` cannot be reached (the message says which and why)."""


@dataclass(frozen=True)
class RunSpec:
    """What a worker needs to run one ``vs-run``: picklable, no client state."""

    name: str
    argv: tuple[str, ...]
    out: str
    timeout_s: float = JOB_TIMEOUT_S


@dataclass(kw_only=True)
class JobOutcome:
    """How a run went, the client's side of it (``reproduce.Job`` and ``sweep.SweepJob`` add what they run)."""

    t0: float = 0.0  # when the kept attempt started (Unix time, on the host it ran on)
    wall_s: float = 0.0
    code: int | None = None
    failed_attempts: list[dict] | None = None  # {exit_code, reason, wall_s, log, host} of each attempt that failed
    failure: str | None = None  # failure_reason_of the attempt kept (None: it passed)
    host: dict | None = None  # where the kept attempt ran (host_info)
    interrupted_attempts: list[dict] | None = None  # attempts whose worker died mid-run

    @property
    def attempts(self) -> int:
        return 1 + len(self.failed_attempts or [])


class JobLike(Protocol):
    """The client-side record of one run: a ``JobOutcome`` with its command, folder, seed, name and MFF."""

    out: Path
    argv: list[str]
    seed: int
    t0: float
    wall_s: float
    code: int | None
    failed_attempts: list[dict] | None
    failure: str | None
    host: dict | None
    interrupted_attempts: list[dict] | None

    @property
    def name(self) -> str: ...

    @property
    def mff(self) -> str: ...

    @property
    def attempts(self) -> int: ...


# --- on the worker -----------------------------------------------------------------------------------------


def host_info() -> dict[str, Any]:
    """Where this task runs: host name, Dask worker address (``local`` outside Dask), pid, CPU model, cores."""
    worker = "local"
    try:
        from distributed import get_worker

        worker = get_worker().address
    except (ImportError, ValueError):
        pass
    return {
        "hostname": socket.gethostname(),
        "worker": worker,
        "pid": os.getpid(),
        "cpu_model": cpu_model(),
        "cores": os.cpu_count(),
    }


def failure_reason_of(out: Path, code: int | None, wall_s: float) -> str | None:
    """Why a finished attempt failed, or None when it did not: a non-zero exit (with vs-run's last message), or
    an exit 0 without the analysis the results read."""
    log = out / "vs-run.log"
    last = ""
    if log.exists():
        lines = [ln.strip() for ln in log.read_text(errors="replace").splitlines() if ln.strip()]
        last = next((ln for ln in reversed(lines) if "vs-run" in ln or "Error" in ln), lines[-1] if lines else "")
    if code == 124:
        return f"stopped after the job timeout ({wall_s:.0f} s wall)"
    if code != 0:
        return f"exit code {code}: {last[:300]}"
    if not (out / "analysis" / "run_figures.json").exists():
        return f"exit 0 but no analysis/run_figures.json (vs-run's analysis failed: {last[:300]})"
    return None


def _sha256(path: Path) -> str | None:
    return hashlib.sha256(path.read_bytes()).hexdigest() if path.exists() else None


def _read_json(path: Path) -> dict | None:
    try:
        out = json.loads(path.read_text())
    except (OSError, ValueError):
        return None
    return out if isinstance(out, dict) else None


def _write_json(path: Path, doc: dict) -> None:
    """``doc`` into ``path`` whole or not at all."""
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(json.dumps(doc, indent=1) + "\n")
    os.replace(tmp, path)


def _executable(argv: list[str] | tuple[str, ...]) -> list[str]:
    """``argv`` with its program from beside this Python when it is there (a worker runs its own install)."""
    exe = Path(sys.executable).parent / argv[0]
    return [str(exe) if exe.exists() else argv[0], *argv[1:]]


def _default_sigint() -> None:
    """In the child before exec: SIGINT back to its default. A run started in the background (``cmd &``
    from a script) inherits SIGINT ignored, and so would every vs-run: _stop's SIGINT would then do nothing."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _stop(proc: subprocess.Popen, grace_s: float = 60.0) -> None:
    """SIGINT (vs-run stops its graph and writes its files), then SIGKILL after ``grace_s``."""
    proc.send_signal(signal.SIGINT)
    try:
        proc.wait(timeout=grace_s)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait()


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _wait_gone(pid: int | None, grace_s: float = 90.0) -> None:
    """Wait for an interrupted attempt's vs-run (it got SIGTERM when its worker died) to end; SIGKILL it after
    ``grace_s``."""
    if not pid:
        return
    deadline = time.monotonic() + grace_s
    while _alive(pid) and time.monotonic() < deadline:
        time.sleep(0.2)
    if _alive(pid):
        os.kill(pid, signal.SIGKILL)


#: the vs-run processes this process supervises (the local pool's; Ctrl-C stops them)
_RUNNING: set[subprocess.Popen] = set()
_RUNNING_LOCK = threading.Lock()


def run_one(spec: RunSpec) -> dict[str, Any]:
    """Run one ``vs-run`` to its end where this task executes (its folder emptied first) and return what the
    client needs: exit code (124: stopped after ``spec.timeout_s``), wall time, start (Unix time), failure,
    host, checksums, the returned files and the attempts a dead worker left unfinished."""
    out = Path(spec.out)
    me = host_info()
    interrupted: list[dict] = []
    previous = _read_json(out / ATTEMPT_RECORD)
    if previous is not None and not previous.get("finished"):
        if previous.get("hostname") == me["hostname"]:
            _wait_gone(previous.get("vs_run_pid"))  # it may still be writing into the folder
        interrupted.append(previous)
        log = out / "vs-run.log"
        if log.exists():
            kept = out.parent / f"{out.name}.interrupted{len(interrupted)}.log"
            shutil.copyfile(log, kept)
            previous["log"] = str(kept)
    if out.exists():  # the run directory holds only this run
        shutil.rmtree(out)
    out.mkdir(parents=True)
    started = time.time()
    attempt = {"name": spec.name, "started": started, "finished": False, **me}
    _write_json(out / ATTEMPT_RECORD, attempt)
    t0 = time.monotonic()
    with open(out / "vs-run.log", "w") as log:
        # dies with this process (a killed Dask worker leaves no vs-run behind it)
        proc = subprocess.Popen(
            pdeathsig.wrap(_executable(spec.argv)),
            stdout=log,
            stderr=subprocess.STDOUT,
            cwd=REPO,
            preexec_fn=_default_sigint,
        )
    _write_json(out / ATTEMPT_RECORD, attempt | {"vs_run_pid": proc.pid})
    with _RUNNING_LOCK:
        _RUNNING.add(proc)
    try:
        try:
            code = proc.wait(timeout=spec.timeout_s)
        except subprocess.TimeoutExpired:
            _stop(proc)
            code = 124
    finally:
        with _RUNNING_LOCK:
            _RUNNING.discard(proc)
    wall = round(time.monotonic() - t0, 1)
    attempt |= {"vs_run_pid": proc.pid, "finished": True, "exit_code": code, "wall_s": wall}
    _write_json(out / ATTEMPT_RECORD, attempt)
    files = {}
    for name in RETURNED_FILES:
        p = out / name
        if p.exists():
            text = p.read_text(errors="replace")
            files[name] = text[-LOG_LIMIT:] if name == "vs-run.log" else text
    return {
        "exit_code": code,
        "wall_s": wall,
        "started_unix": started,
        "failure": failure_reason_of(out, code, wall),
        "host": me,
        "sha256": {name: _sha256(out / name) for name in RECORDED_FILES},
        "files": files,
        "interrupted_attempts": interrupted,
    }


# --- on the client -----------------------------------------------------------------------------------------


@contextmanager
def executor(scheduler: str | None, jobs: int) -> Iterator[tuple[cf.Executor, str]]:
    """The executor runs go through, and a line saying what it is: ``jobs`` local slots, or the Dask cluster at
    ``scheduler`` (``tcp://HOST:8786``; one run per worker thread: start workers with ``--nthreads 1``)."""
    if not scheduler:
        with cf.ThreadPoolExecutor(max_workers=max(1, jobs), thread_name_prefix="vs-run") as ex:
            yield ex, f"local pool, {max(1, jobs)} at once"
        return
    from distributed import Client

    try:
        client = Client(scheduler, timeout=CONNECT_TIMEOUT_S)
    except (OSError, TimeoutError, ValueError) as exc:
        raise SchedulerError(f"cannot reach the Dask scheduler {scheduler} ({type(exc).__name__}: {exc})") from None
    with client:
        workers = client.scheduler_info().get("workers", {})
        slots = sum(int(w.get("nthreads", 1)) for w in workers.values())
        where = f"Dask scheduler {scheduler}, {len(workers)} workers, {slots} slots"
        if not workers:
            where += " (no worker yet: the runs wait until one joins)"
        # pure=False: two runs of one command are two tasks (a retry must run again, not reuse a result)
        yield client.get_executor(pure=False), where


def stop_local_runs() -> None:
    """SIGINT (then SIGKILL) to every vs-run this process supervises."""
    with _RUNNING_LOCK:
        procs = list(_RUNNING)
    for p in procs:
        _stop(p)


def add_run_options(ap: argparse.ArgumentParser) -> argparse.ArgumentParser:
    """The options of every command that runs vs-runs through ``run_jobs`` (reproduce, sweep)."""
    ap.add_argument("--jobs", type=int, default=1, help="runs at once on this host (each in its own ROS domain)")
    ap.add_argument(
        "--scheduler",
        metavar="tcp://HOST:8786",
        help="run on this Dask distributed cluster instead (one run per worker thread; docs/RUNNING.md)",
    )
    ap.add_argument("--retries", type=int, default=1, help="attempts more for a run that fails (default 1)")
    ap.add_argument("--job-timeout", type=float, default=JOB_TIMEOUT_S, help="wall seconds before a run is failed")
    ap.add_argument("--allow-dirty", action="store_true", help="run on a tree with uncommitted changes (marked)")
    ap.add_argument("--resume", action="store_true", help="keep the runs that passed at this commit; run the rest")
    ap.add_argument("--dry-run", action="store_true", help="print the vs-run commands and stop")
    return ap


def preflight(prog: str, jobs: list, a: argparse.Namespace, refusal: str | None, commit: str) -> int | None:
    """What ``add_run_options`` asks before anything runs: ``--dry-run`` prints each command (exit 0); a dirty
    tree (``refusal``) without ``--allow-dirty``, or ``--resume`` on a tree that is not one clean ``commit``,
    is refused in one line (exit 2). None: go on."""
    if a.dry_run:
        for j in jobs:
            print(" ".join(j.argv))
        return 0
    if not a.allow_dirty and refusal:
        print(f"{prog}: {refusal}", file=sys.stderr)
        return 2
    if a.resume and (commit.endswith("-dirty") or commit.startswith("unknown")):
        print(f"{prog}: --resume needs a clean tree at one commit (got {commit[:16]})", file=sys.stderr)
        return 2
    return None


def outcome(job: JobLike) -> dict[str, Any]:
    """How a finished run went, as its record and the results give it."""
    return {
        "exit_code": job.code,
        "failure": job.failure,
        "wall_s": job.wall_s,
        "host": job.host,
        "attempts": job.attempts,
        "failed_attempts": list(job.failed_attempts or []),
        "interrupted_attempts": list(job.interrupted_attempts or []),
    }


def write_record(job: JobLike, sha256: dict[str, str | None] | None = None) -> None:
    """The finished run's job.json (what ``--resume`` reads to keep it), written whole or not at all."""
    record = {
        "argv": job.argv,
        **outcome(job),
        "sha256": sha256 if sha256 is not None else {name: _sha256(job.out / name) for name in RECORDED_FILES},
        "finished": datetime.now(UTC).strftime("%Y-%m-%d %H:%M:%S UTC"),
    }
    _write_json(job.out / JOB_RECORD, record)


def _bring_back(job: JobLike, files: dict[str, str]) -> None:
    """Write the files a task returned into the client's copy of the run's folder, where they differ (a worker
    on another host; on this host or a shared ``--out`` they are already there)."""
    for name, text in files.items():
        p = job.out / name
        if not p.exists() or p.read_text(errors="replace") != text:
            p.parent.mkdir(parents=True, exist_ok=True)
            p.write_text(text)


def run_jobs(
    jobs: list,
    n_parallel: int = 1,
    say: Callable[[str], None] = print,
    *,
    retries: int = 1,
    timeout_s: float = JOB_TIMEOUT_S,
    pool: cf.Executor | None = None,
    tag: str = "reproduce",
) -> list:
    """Run every job's ``vs-run`` as a task of ``pool`` (default: a local pool of ``n_parallel`` slots); records
    each one's wall time, exit code and host. A failed attempt (``failure_reason_of``) is run again, up to
    ``retries`` times, its log kept beside the run's folder; a job past ``timeout_s`` wall is stopped (exit 124).
    Ctrl-C stops the local runs and cancels the queued ones."""
    if pool is None:
        with executor(None, n_parallel) as (own, _):
            return run_jobs(jobs, n_parallel, say, retries=retries, timeout_s=timeout_s, pool=own, tag=tag)
    futures: dict[cf.Future, Any] = {}

    def submit(j: Any) -> None:
        j.out.parent.mkdir(parents=True, exist_ok=True)
        futures[pool.submit(run_one, RunSpec(j.name, tuple(j.argv), str(j.out), timeout_s))] = j

    for j in jobs:
        submit(j)
    say(f"[{tag}] queued {len(jobs)} run(s)")
    done: list = []
    try:
        while futures:
            finished, _ = cf.wait(list(futures), timeout=1.0, return_when=cf.FIRST_COMPLETED)
            for fut in finished:
                j = futures.pop(fut)
                try:
                    r = fut.result()
                except Exception as exc:  # the task itself failed (e.g. Dask gave up after dead workers)
                    r = {"exit_code": None, "wall_s": 0.0, "started_unix": time.time(), "host": None, "files": {},
                         "failure": f"the task failed: {type(exc).__name__}: {exc}"[:400], "sha256": None,
                         "interrupted_attempts": []}  # fmt: skip
                j.code, j.wall_s, j.t0, j.host = r["exit_code"], r["wall_s"], r["started_unix"], r["host"]
                j.interrupted_attempts = [*(j.interrupted_attempts or []), *r["interrupted_attempts"]]
                _bring_back(j, r["files"])
                why = r["failure"]
                where = f" on {r['host']['hostname']} ({r['host']['worker']})" if r["host"] else ""
                if why is not None and j.attempts <= retries:
                    kept = j.out.parent / f"{j.out.name}.attempt{j.attempts}.log"
                    kept.write_text(r["files"].get("vs-run.log", ""))
                    j.failed_attempts = [
                        *(j.failed_attempts or []),
                        {"exit_code": j.code, "reason": why, "wall_s": j.wall_s, "log": str(kept), "host": j.host},
                    ]
                    say(f"[{tag}] {j.name}: attempt {j.attempts - 1} failed{where} ({why}); running it again")
                    submit(j)
                    continue
                j.failure = why
                done.append(j)
                if j.out.exists():
                    write_record(j, r["sha256"])
                say(f"[{tag}] {j.name}: exit {j.code}, wall {j.wall_s:.0f} s{where}" + (f" ({why})" if why else ""))
    except KeyboardInterrupt:
        for fut in futures:
            fut.cancel()
        stop_local_runs()
        raise
    return done


def resumable(job: JobLike, expected: str) -> str | None:
    """Why a finished run in ``job.out`` cannot be kept by ``--resume`` (None: keep it, and ``job`` now holds its
    exit code, wall time, host and failed attempts). Kept: the same command, passed, its files unchanged since it
    finished (checksums; a recording that stayed on the worker host it names is not checked here), recorded at
    ``expected`` (a clean commit) with this job's seed and MFF."""
    if expected.endswith("-dirty") or expected.startswith("unknown"):
        return f"the tree is not one clean commit ({expected[:16]})"
    path = job.out / JOB_RECORD
    if not path.exists():
        return "no job.json (not run, or stopped midway)"
    record = _read_json(path)
    if record is None:
        return "job.json is unreadable"
    if record.get("argv") != job.argv:
        return "its command differs"
    if record.get("exit_code") != 0 or record.get("failure"):
        return f"it failed ({record.get('failure') or 'exit ' + str(record.get('exit_code'))})"
    sums = record.get("sha256") or {}
    if set(sums) != set(RECORDED_FILES):
        return "job.json has no checksums of the run's files"
    elsewhere = (record.get("host") or {}).get("hostname") not in (None, socket.gethostname())
    changed = [
        name
        for name in RECORDED_FILES
        if not (elsewhere and not (job.out / name).exists()) and _sha256(job.out / name) != sums[name]
    ]
    if changed:
        return f"{', '.join(changed)} changed since the run finished"
    figures = _read_json(job.out / "analysis" / "run_figures.json")
    run = (figures or {}).get("run") or {}
    got = str(run.get("git_commit") or "none")
    if got != expected:
        return f"it ran at {got[:10]}, not {expected[:10]}"
    if run.get("seed") != str(job.seed) or run.get("mff") != job.mff:
        return f"its recording has seed {run.get('seed')}, MFF {run.get('mff')}"
    job.code, job.wall_s = 0, float(record["wall_s"])
    job.failed_attempts = list(record.get("failed_attempts") or [])
    job.interrupted_attempts = list(record.get("interrupted_attempts") or [])
    job.host = record.get("host")
    return None


def plan_resume(jobs: list, expected: str) -> tuple[list, list, dict[str, str]]:
    """``--resume``: (the jobs kept, the jobs to run, why each one to run is not kept)."""
    kept, to_run, why = [], [], {}
    for j in jobs:
        reason = resumable(j, expected)
        if reason is None:
            kept.append(j)
        else:
            to_run.append(j)
            why[j.name] = reason
    return kept, to_run, why


def check_commits(runs: list[dict], expected: str) -> list[str]:
    """The runs whose recorded commit is not ``expected`` (``sha`` or ``sha-dirty``), as 'name (commit)'."""
    odd = []
    for r in runs:
        got = str((r.get("run") or {}).get("git_commit") or "none")
        if got != expected:
            odd.append(f"{r['name']} ({got[:10]}{'-dirty' if got.endswith('-dirty') else ''})")
    return odd
