"""A ROS graph of real node processes: its own domain, localhost discovery, its own log directory.

Pure Python (no rclpy), shared by the pytest harness (``vs_testing``) and the orchestrator
(``vs-run``). Nodes are started with ``subprocess`` (fork + exec, never a bare fork: forking a process that
has used rclpy hangs the child), each in its own process group, with its parameters in a YAML file passed
through ``--params-file``. ``stop()`` sends SIGINT, escalates to SIGTERM and SIGKILL after grace periods,
and removes the Fast DDS shared-memory segments that killed processes leave in /dev/shm.
"""

from __future__ import annotations

import fcntl
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

import yaml

from vs_interfaces.runtime import dds_environment

from . import pdeathsig

#: Domain ids handed out by ``DomainLease`` (Fast DDS accepts 0..232; 0 is left to users' own graphs).
DOMAIN_RANGE = range(20, 230)
LOCK_DIR = Path(tempfile.gettempdir()) / "vs_suite_domains"


class DomainLease:
    """An exclusive ROS_DOMAIN_ID for this process, held by an flock until ``release()``.

    Unique across concurrent pytest workers, test runs and ``vs-run`` invocations on this machine.
    """

    def __init__(self, preferred: int | None = None):
        LOCK_DIR.mkdir(parents=True, exist_ok=True)
        candidates = list(DOMAIN_RANGE)
        start = (os.getpid() * 7 + int(time.monotonic_ns() // 1000)) % len(candidates)
        order = candidates[start:] + candidates[:start]
        if preferred is not None:
            order = [preferred] + [d for d in order if d != preferred]
        for d in order:
            f = open(LOCK_DIR / f"{d}.lock", "w")
            try:
                fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError:
                f.close()
                continue
            self.domain_id, self._file = d, f
            return
        raise RuntimeError(f"no free ROS domain id in {DOMAIN_RANGE} (locks in {LOCK_DIR})")

    def release(self) -> None:
        if self._file is not None:
            fcntl.flock(self._file, fcntl.LOCK_UN)
            self._file.close()
            self._file = None


def graph_environment(domain_id: int, log_dir: Path, *, localhost: bool = True, base: dict | None = None) -> dict:
    """Environment for every process of one graph."""
    env = dds_environment(base)
    env["ROS_DOMAIN_ID"] = str(domain_id)
    if localhost:
        env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    env.pop("ROS_LOCALHOST_ONLY", None)
    env["ROS_LOG_DIR"] = str(log_dir)
    env["PYTHONUNBUFFERED"] = "1"
    return env


def executable(name: str) -> str:
    """Path of a suite console script (``vs-sim`` ...), next to this interpreter first."""
    cand = Path(sys.executable).parent / name
    if cand.exists():
        return str(cand)
    found = shutil.which(name)
    if not found:
        raise FileNotFoundError(f"executable {name!r} not found next to {sys.executable} or on PATH")
    return found


def _rcl_params(params: dict) -> dict:
    """rcl cannot parse a list mixing integers and floats: write such lists as floats."""
    out = {}
    for k, v in params.items():
        if (
            isinstance(v, list)
            and any(isinstance(x, float) for x in v)
            and all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in v)
        ):
            v = [float(x) for x in v]
        out[k] = v
    return out


@dataclass
class NodeProcess:
    name: str
    cmd: list[str]
    log_path: Path
    proc: subprocess.Popen
    started: float = field(default_factory=time.monotonic)

    def alive(self) -> bool:
        return self.proc.poll() is None

    @property
    def returncode(self) -> int | None:
        return self.proc.poll()

    def log_tail(self, lines: int = 30) -> str:
        try:
            text = self.log_path.read_text(errors="replace").splitlines()
        except OSError:
            return "(no log)"
        return "\n".join(text[-lines:])

    def signal(self, sig: int) -> None:
        if self.alive():
            try:
                os.killpg(self.proc.pid, sig)
            except ProcessLookupError:
                pass

    def stop(self, grace: float = 5.0, *, interrupted: bool = False) -> int | None:
        """SIGINT, then SIGTERM after ``grace`` s, then SIGKILL; returns the exit code.

        ``interrupted``: SIGINT was already sent (do not send it twice: a second one would land in the
        node's own shutdown)."""
        for sig, wait in ((signal.SIGINT, grace), (signal.SIGTERM, 2.0), (signal.SIGKILL, 5.0)):
            if not self.alive():
                break
            if not (interrupted and sig == signal.SIGINT):
                self.signal(sig)
            try:
                self.proc.wait(timeout=wait)
            except subprocess.TimeoutExpired:
                continue
        # the process group may hold children of the node: make sure none is left
        try:
            os.killpg(self.proc.pid, signal.SIGKILL)
        except (ProcessLookupError, PermissionError):
            pass
        return self.proc.poll()


class ProcessGraph:
    """A set of node processes sharing one private ROS graph."""

    def __init__(self, workdir: Path | str | None = None, *, domain_id: int | None = None, localhost: bool = True):
        self._own_dir = workdir is None
        self.workdir = Path(workdir) if workdir is not None else Path(tempfile.mkdtemp(prefix="vs_graph_"))
        self.workdir.mkdir(parents=True, exist_ok=True)
        self.log_dir = self.workdir / "logs"
        self.log_dir.mkdir(exist_ok=True)
        self._lease = DomainLease(domain_id)
        self.domain_id = self._lease.domain_id
        self.env = graph_environment(self.domain_id, self.log_dir / "ros", localhost=localhost)
        self.nodes: dict[str, NodeProcess] = {}

    # -- starting ---------------------------------------------------------------------------------------
    def write_params(self, name: str, params: dict) -> Path:
        path = self.workdir / f"{name}.params.yaml"
        path.write_text(yaml.safe_dump({"/**": {"ros__parameters": _rcl_params(params)}}, sort_keys=True))
        return path

    def start_node(
        self,
        exe: str,
        params: dict | None = None,
        *,
        name: str | None = None,
        args: list[str] | None = None,
        ros_args: list[str] | None = None,
        env: dict | None = None,
    ) -> NodeProcess:
        """Start ``exe`` (a suite console script name or a path) as its own process in this graph."""
        name = name or Path(exe).name
        if name in self.nodes:
            raise ValueError(f"a node named {name!r} is already in this graph")
        cmd = [executable(exe) if "/" not in exe else exe] + list(args or [])
        extra = list(ros_args or [])
        if params or extra:
            cmd.append("--ros-args")
            if params:
                cmd += ["--params-file", str(self.write_params(name, params))]
            cmd += extra
        log_path = self.log_dir / f"{name}.log"
        log = open(log_path, "ab")
        proc_env = dict(self.env)
        if env:
            proc_env.update(env)
        proc = subprocess.Popen(
            pdeathsig.wrap(cmd),  # dies with this process, even a SIGKILLed one: no orphan node
            stdout=log,
            stderr=subprocess.STDOUT,
            stdin=subprocess.DEVNULL,
            env=proc_env,
            cwd=str(self.workdir),
            start_new_session=True,
        )
        log.close()
        node = NodeProcess(name, cmd, log_path, proc)
        self.nodes[name] = node
        return node

    def dead_nodes(self) -> list[NodeProcess]:
        return [n for n in self.nodes.values() if not n.alive()]

    # -- stopping ---------------------------------------------------------------------------------------
    def stop(self, grace: float = 5.0) -> dict[str, int | None]:
        """Stop every node (SIGINT to all first, then escalate per node), clean shared memory."""
        for n in self.nodes.values():
            n.signal(signal.SIGINT)
        codes = {name: n.stop(grace, interrupted=True) for name, n in self.nodes.items()}
        clean_shm(self.env)
        return codes

    def close(self) -> None:
        self.stop()
        self._lease.release()
        if self._own_dir and os.environ.get("VS_KEEP_GRAPH_DIR") != "1":
            shutil.rmtree(self.workdir, ignore_errors=True)

    def __enter__(self) -> ProcessGraph:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def clean_shm(env: dict | None = None) -> None:
    """Remove Fast DDS shared-memory segments whose owners are gone (``fastdds shm clean``)."""
    exe = Path(sys.executable).parent / "fastdds"
    if not exe.exists():
        return
    subprocess.run(
        [str(exe), "shm", "clean"],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        env=env or os.environ,
        timeout=60,
        check=False,
    )


def fastdds_shm_files() -> set[str]:
    """Names of Fast DDS files in /dev/shm (segments, port locks, semaphores)."""
    try:
        return {p for p in os.listdir("/dev/shm") if "fastrtps" in p or "fastdds" in p}
    except FileNotFoundError:
        return set()


def shm_files_in_use() -> set[str]:
    """Fast DDS files in /dev/shm that a live process has mapped or open (scanned from /proc)."""
    used: set[str] = set()
    for pid in os.listdir("/proc"):
        if not pid.isdigit():
            continue
        try:
            with open(f"/proc/{pid}/maps") as f:
                for line in f:
                    if "/dev/shm/" in line:
                        used.add(line.rsplit("/dev/shm/", 1)[1].strip())
            for fd in os.listdir(f"/proc/{pid}/fd"):
                try:
                    target = os.readlink(f"/proc/{pid}/fd/{fd}")
                except OSError:
                    continue
                if target.startswith("/dev/shm/"):
                    used.add(target[len("/dev/shm/") :])
        except (OSError, ValueError):
            continue
    return used


def leaked_shm_files(before: set[str]) -> set[str]:
    """Fast DDS shared-memory *segments* created since ``before`` that no live process uses: left behind by
    dead processes. Port files (``fastrtps_port<N>`` and their mutexes) are not counted: Fast DDS keeps one
    per port number and reuses it across processes (a clean exit leaves them too), so they do not grow."""
    new = {f for f in fastdds_shm_files() - before if "port" not in f}
    return new - shm_files_in_use()
