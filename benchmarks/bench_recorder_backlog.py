"""vs-record's resident memory before and after a backlog: the recorder stopped (SIGSTOP) for a few seconds mid-run.

    .venv/bin/python benchmarks/bench_recorder_backlog.py    # -> benchmarks/results/recorder_backlog.json

One realtime `vs-run e2_dynamic` per row, every image recorded (the defaults). Once a second: vs-record's resident
memory split as the kernel counts it (``/proc/PID/status``: RssAnon, the process's own heap and stacks; RssFile,
mapped files and libraries; RssShmem, shared memory, here the DDS shared-memory transport's segments). At
``--stop-at`` seconds of wall time the recorder is stopped for the row's ``stop_s`` seconds and continued: the
publishers keep publishing, so it returns to a backlog, as it does when the hypervisor takes the VM's CPU (the
soak's steal time). Per row: the mean of each part over a window before the stop and over the run's last
``--after`` seconds (the control row stops for 0 s).
"""

from __future__ import annotations

import argparse
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import psutil

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(ROOT))

from vs_interfaces.provenance import LoadSampler, generated_by, read_result, replace_block, write_result  # noqa: E402

RESULT = HERE / "results" / "recorder_backlog.json"
DOC = ROOT / "docs" / "RELIABILITY.md"
BLOCK = "recorder_backlog"
VS_RUN = str(Path(sys.executable).parent / "vs-run")
PARTS = ("VmRSS", "RssAnon", "RssFile", "RssShmem")


def parts(pid: int) -> dict[str, float]:
    """The recorder's resident memory [MiB] by part (``PARTS``), from /proc/PID/status."""
    out = {}
    with open(f"/proc/{pid}/status") as f:
        for line in f:
            key = line.split(":", 1)[0]
            if key in PARTS:
                out[key] = int(line.split()[1]) / 1024
    return out


def recorder_pid(root: psutil.Process) -> int | None:
    for p in root.children(recursive=True):
        try:
            if any(a.endswith("vs-record") for a in p.cmdline()):
                return p.pid
        except psutil.Error:
            continue
    return None


def run_row(stop_s: float, duration: float, stop_at: float, before: float, after: float) -> dict:
    work = Path(tempfile.mkdtemp(prefix="vs_backlog_"))
    cmd = [VS_RUN, "e2_dynamic", "--quiet", "--out", str(work / "run"), "--set", f"duration={duration:g}",
           "--set", "clock_mode=realtime"]  # fmt: skip
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    root = psutil.Process(proc.pid)
    samples: list[tuple[float, dict[str, float]]] = []
    pid, t_stop, t0 = None, None, time.monotonic()
    while proc.poll() is None:
        t = time.monotonic() - t0
        pid = pid or recorder_pid(root)
        if pid is not None:
            try:
                samples.append((t, parts(pid)))
                if t_stop is None and t >= stop_at:
                    t_stop = t
                    if stop_s > 0:
                        os.kill(pid, signal.SIGSTOP)
                        time.sleep(stop_s)
                        os.kill(pid, signal.SIGCONT)
            except (OSError, ProcessLookupError):
                pass
        time.sleep(1.0)
    if t_stop is None:
        raise RuntimeError(f"the run ended before {stop_at} s (exit {proc.returncode}): {' '.join(cmd)}")
    return {
        "stop_s": stop_s,
        "stopped_at_s": round(t_stop, 1),
        "exit": proc.returncode,
        **step(samples, t_stop, before, after),
        "series": [[round(t, 1), s["VmRSS"]] for t, s in samples],
    }


def step(samples: list[tuple[float, dict[str, float]]], t_stop: float, before: float, after: float) -> dict:
    """Each part's mean over the ``before`` seconds up to the stop and over the last ``after`` seconds sampled, and
    the difference (after less before)."""
    t_end = samples[-1][0]

    def mean(lo: float, hi: float) -> dict[str, float]:
        win = [s for t, s in samples if lo <= t <= hi]
        if not win:
            raise ValueError(f"no sample between {lo:.1f} s and {hi:.1f} s")
        return {k: round(sum(s[k] for s in win) / len(win), 2) for k in PARTS}

    pre, post = mean(t_stop - before, t_stop), mean(t_end - after, t_end)
    return {"before_mib": pre, "after_mib": post, "step_mib": {k: round(post[k] - pre[k], 2) for k in PARTS}}


def _signed(mib: float) -> str:
    """+1.2 / -0.7 / +0.0 (a change that rounds to zero is shown without a sign's minus)."""
    return f"{round(mib, 1) + 0.0:+.1f}"


def docs_block(doc: dict) -> str:
    """The RELIABILITY.md table: per row, each part before the stop and its step after it."""
    f = doc["figures"]
    lines = [
        "| recorder stopped for | resident before → after | own heap (RssAnon) | files (RssFile) "
        "| shared memory (RssShmem) |",
        "|---|---|---|---|---|",
    ]
    for r in f["rows"]:
        b, a, st = r["before_mib"], r["after_mib"], r["step_mib"]
        lines.append(
            f"| {r['stop_s']:g} s | {b['VmRSS']:.1f} → {a['VmRSS']:.1f} MiB | {_signed(st['RssAnon'])} MiB | "
            f"{_signed(st['RssFile'])} MiB | {_signed(st['RssShmem'])} MiB |"
        )
    lines += [
        "",
        f"`vs-run {f['scenario']}`, realtime, {f['duration_s']:g} s per row, the recorder stopped (SIGSTOP) at "
        f"{f['rows'][0]['stopped_at_s']:g} s. "
        + generated_by("benchmarks/bench_recorder_backlog.py", "benchmarks/results/recorder_backlog.json", doc),
    ]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--stops", type=float, nargs="+", default=[0.0, 5.0], help="seconds stopped, one row each")
    ap.add_argument("--duration", type=float, default=100.0, help="sim seconds per run")
    ap.add_argument("--stop-at", type=float, default=40.0, help="wall seconds into the run")
    ap.add_argument("--before", type=float, default=15.0, help="the window before the stop [s]")
    ap.add_argument("--after", type=float, default=40.0, help="the run's last seconds averaged [s]")
    ap.add_argument("--out", type=Path, default=RESULT)
    ap.add_argument("--docs-only", action="store_true", help="only the docs/RELIABILITY.md block, from --out")
    args = ap.parse_args(argv)
    if not args.docs_only:
        with LoadSampler() as load:
            rows = [run_row(s, args.duration, args.stop_at, args.before, args.after) for s in args.stops]
        figures = {"scenario": "e2_dynamic", "duration_s": args.duration, "rows": rows}
        write_result(args.out, figures, load=load, command=sys.argv)
    doc = read_result(args.out)
    if args.out.resolve() == RESULT.resolve():
        replace_block(DOC, BLOCK, docs_block(doc))
    for r in doc["figures"]["rows"]:
        steps = ", ".join(f"{k} {_signed(v)}" for k, v in r["step_mib"].items())
        pre, post = r["before_mib"]["VmRSS"], r["after_mib"]["VmRSS"]
        print(f"stopped {r['stop_s']:g} s: before {pre:.1f} MiB, after {post:.1f} MiB ({steps})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
