"""Where a figure came from: the commit, the date, the machine and its load (no rclpy, stdlib only).

Every figure that reaches docs/ or a README is read from a JSON file that a script wrote with
:func:`write_result`; the file carries :func:`provenance` beside the figures, so a reader can tell which
commit produced them, whether the tree was clean, and how loaded the 2-core machine was while they were
measured. :class:`LoadSampler` records the load average during a measurement (not only before it), and
:func:`quiet` is the one definition of "a quiet machine" that benchmarks use before they call a run quiet.

    with LoadSampler() as load:
        figures = measure()
    write_result("benchmarks/results/bench_x.json", figures, load=load, command=sys.argv)

A generated table then goes into a README or doc between two markers with :func:`replace_block` (the one
docs-block writer every benchmark uses): ``<!-- name:begin -->`` ... ``<!-- name:end -->``.
"""

from __future__ import annotations

import json
import os
import platform
import socket
import subprocess
import threading
import time
from collections.abc import Mapping, Sequence
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

REPO = Path(__file__).resolve().parent.parent

# A run is "quiet" when the 1-minute load average stays below this fraction of the cores (other processes
# then take less than a quarter of the machine); above it, wall-clock figures are marked as loaded.
QUIET_LOAD_PER_CORE = 0.25


def _git(*args: str, repo: Path = REPO) -> str | None:
    try:
        out = subprocess.run(["git", "-C", str(repo), *args], capture_output=True, text=True, timeout=10)
    except (OSError, subprocess.SubprocessError):
        return None
    return out.stdout.strip() if out.returncode == 0 else None


#: Generated outputs that do not make a tree dirty: a figure depends on the code, not on them, and ``make bench``
#: writes them script after script (the JSON results, the docs and READMEs the tables go into).
GENERATED_PATHSPEC = (":(exclude)benchmarks/results", ":(exclude,glob)**/*.md")


def git_state(repo: Path = REPO) -> dict[str, Any]:
    """``{"git_commit": sha or "unknown", "git_dirty": bool or None}`` (tracked files only count as dirty, and
    not the generated outputs of ``GENERATED_PATHSPEC``)."""
    sha = _git("rev-parse", "HEAD", repo=repo)
    if not sha:
        return {"git_commit": "unknown", "git_dirty": None}
    status = _git("status", "--porcelain", "--untracked-files=no", "--", ".", *GENERATED_PATHSPEC, repo=repo)
    return {"git_commit": sha, "git_dirty": bool(status)}


def repo_relative(path: str | Path, repo: Path = REPO) -> str:
    """``path`` relative to the repository when it lies inside it (as a user types it there), else absolute."""
    p = Path(path).resolve()
    return str(p.relative_to(repo)) if p.is_relative_to(repo) else str(p)


def git_commit(repo: Path = REPO) -> str:
    """The commit as one string: the sha, with ``-dirty`` appended when tracked files have changes."""
    state = git_state(repo)
    return str(state["git_commit"]) + ("-dirty" if state["git_dirty"] else "")


def cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def loadavg() -> list[float]:
    return [round(x, 2) for x in os.getloadavg()]


def quiet(load_1min: float, cores: int | None = None) -> bool:
    """True when a 1-minute load average leaves the machine quiet (see ``QUIET_LOAD_PER_CORE``)."""
    return load_1min < QUIET_LOAD_PER_CORE * (cores or os.cpu_count() or 1)


def wait_until_quiet(max_wait_s: float, poll_s: float = 5.0) -> float:
    """Sleep until the 1-minute load average says quiet, at most ``max_wait_s``; the seconds waited.

    The load average trails the machine by about a minute: a benchmark that follows another one would otherwise
    see the first one's load as 'before' and be reported not quiet although nothing else ran."""
    t0 = time.monotonic()
    while not quiet(os.getloadavg()[0]) and time.monotonic() - t0 < max_wait_s:
        time.sleep(poll_s)
    return time.monotonic() - t0


def provenance(repo: Path = REPO) -> dict[str, Any]:
    """Commit, dirty flag, UTC date, host, CPU model, core count and the load average now."""
    return {
        **git_state(repo),
        "date": datetime.now(UTC).isoformat(timespec="seconds"),
        "host": socket.gethostname(),
        "cpu_model": cpu_model(),
        "cores": os.cpu_count(),
        "python": platform.python_version(),
        "loadavg": loadavg(),
    }


class LoadSampler:
    """Samples the 1-minute load average every ``period`` seconds while a measurement runs.

    ``before`` is the load when it started; ``summary()`` gives before / mean / max during, and whether the
    machine was quiet when it started (the load during a run includes the run's own processes)."""

    def __init__(self, period: float = 2.0):
        self.period = period
        self.before: list[float] = []
        self.samples: list[float] = []
        self.started: dict[str, Any] = {}
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None

    def __enter__(self) -> LoadSampler:
        self.before = loadavg()
        self.samples = [self.before[0]]
        self.started = git_state()
        self._thread = threading.Thread(target=self._run, name="load-sampler", daemon=True)
        self._thread.start()
        return self

    def _run(self) -> None:
        while not self._stop.wait(self.period):
            self.samples.append(loadavg()[0])

    def __exit__(self, *exc: object) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join()
        self.samples.append(loadavg()[0])

    def summary(self) -> dict[str, Any]:
        during = self.samples or [float("nan")]
        peak = max(during)
        return {
            "before": self.before,
            "during_mean": round(sum(during) / len(during), 2),
            "during_max": round(peak, 2),
            # judged on the load before the run: during it, the measured processes load the machine themselves
            "quiet": quiet(self.before[0]) if self.before else False,
        }


def write_result(
    path: str | Path,
    figures: Mapping[str, Any],
    *,
    load: LoadSampler | None = None,
    command: Sequence[str] | str | None = None,
    repo: Path = REPO,
) -> Path:
    """Write ``figures`` as JSON with :func:`provenance` (and the load during the run) beside them.

    With ``load``, the commit recorded is the one the measurement started at; if the tree changed while it ran
    (a commit, or an edit of tracked files), ``tree_changed_during_run`` says so."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    doc: dict[str, Any] = {"provenance": provenance(repo)}
    if command is not None:
        doc["provenance"]["command"] = command if isinstance(command, str) else " ".join(map(str, command))
    if load is not None:
        doc["provenance"]["load"] = load.summary()
        # the tree the measurement ran on is the one at its start: a commit (or an edit) while it ran is recorded
        if load.started and load.started != git_state(repo):
            doc["provenance"].update(load.started)
            doc["provenance"]["tree_changed_during_run"] = True
    doc["figures"] = dict(figures)
    path.write_text(json.dumps(doc, indent=2, sort_keys=False, default=_jsonable) + "\n")
    return path


def read_result(path: str | Path) -> dict[str, Any]:
    """The JSON that :func:`write_result` wrote (``{"provenance": ..., "figures": ...}``)."""
    doc: dict[str, Any] = json.loads(Path(path).read_text())
    return doc


def provenance_line(doc: Mapping[str, Any]) -> str:
    """One line for a generated table's caption: commit, date, load, machine."""
    p = doc.get("provenance", doc)
    load = p.get("load") or {}
    dirty = " (uncommitted changes)" if p.get("git_dirty") else ""
    during = (
        (
            f", load during {load.get('during_mean')} mean / {load.get('during_max')} max"
            f"{'' if load.get('quiet') else ' (not quiet)'}"
        )
        if load
        else ""
    )
    return (
        f"commit {str(p.get('git_commit', 'unknown'))[:10]}{dirty}, {p.get('date', '?')}, "
        # the sampler's reading before the measurement (what 'quiet' is judged on); else the one at writing time
        f"load {'before' if load.get('before') else 'at writing'} {load.get('before') or p.get('loadavg', '?')}"
        f"{during}, {p.get('cores', '?')} cores {p.get('cpu_model', '')}"
    )


def generated_by(script: str, result: str, doc: Mapping[str, Any]) -> str:
    """A generated table's closing sentence: the script run with the venv's python, the results file it wrote, and
    ``provenance_line``."""
    return f"Generated by `.venv/bin/python {script}` -> `{result}`; {provenance_line(doc)}."


class DocsBlockError(ValueError):
    """A generated block's markers are missing, repeated or out of order (the message names file and marker)."""


def block_markers(name: str) -> tuple[str, str]:
    """The begin / end markers of the generated block ``name``: ``<!-- name:begin -->``, ``<!-- name:end -->``."""
    return f"<!-- {name}:begin -->", f"<!-- {name}:end -->"


def replace_block_text(
    text: str, name: str, body: str, *, markers: tuple[str, str] | None = None, missing: str = "raise"
) -> str:
    """``text`` with the block between the markers of ``name`` replaced by ``body`` (markers kept, one newline
    on each side of ``body``).

    ``markers`` overrides :func:`block_markers` (for docs with their own marker style). When neither marker is
    in ``text``: ``missing="raise"`` raises :class:`DocsBlockError`, ``"append"`` appends the block at the end.
    One marker without the other, a repeated marker or an end before its begin always raises."""
    if missing not in ("raise", "append"):
        raise ValueError(f"missing must be 'raise' or 'append', not {missing!r}")
    begin, end = markers or block_markers(name)
    n_begin, n_end = text.count(begin), text.count(end)
    block = f"{begin}\n{body}\n{end}"
    if n_begin == 0 and n_end == 0:
        if missing == "append":
            return text.rstrip("\n") + "\n\n" + block + "\n"
        raise DocsBlockError(f"no generated block {name!r}: the markers {begin} ... {end} are missing")
    if n_begin != 1 or n_end != 1:
        raise DocsBlockError(
            f"generated block {name!r}: {begin} found {n_begin} times, {end} {n_end} times (want once each)"
        )
    a, b = text.index(begin), text.index(end)
    if b < a:
        raise DocsBlockError(f"generated block {name!r}: {end} comes before {begin}")
    return text[:a] + block + text[b + len(end) :]


def replace_block(
    path: str | Path, name: str, body: str, *, markers: tuple[str, str] | None = None, missing: str = "raise"
) -> bool:
    """Replace the generated block ``name`` of the file ``path`` by ``body`` (see :func:`replace_block_text`);
    the error names the file. Returns whether the file changed (it is written only then)."""
    path = Path(path)
    old = path.read_text()
    try:
        new = replace_block_text(old, name, body, markers=markers, missing=missing)
    except DocsBlockError as e:
        raise DocsBlockError(f"{path}: {e}") from None
    if new == old:
        return False
    path.write_text(new)
    return True


def _jsonable(x: Any) -> Any:
    try:
        import numpy as np
    except ImportError:  # pragma: no cover
        np = None  # type: ignore[assignment]
    if np is not None:
        if isinstance(x, np.generic):
            return x.item()
        if isinstance(x, np.ndarray):
            return x.tolist()
    if isinstance(x, Path):
        return str(x)
    raise TypeError(f"not JSON-serialisable: {type(x).__name__}")
