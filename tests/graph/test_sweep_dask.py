"""vs-run sweep on Dask distributed (issue #30, item 4): a real ``LocalCluster`` with two worker processes, each
run a task that starts a real ``vs-run`` graph.

* A two-run sweep gives both results with their provenance (the worker each ran on, its host and commit), and the
  same sweep on the local pool records the same messages (lockstep: where a run ran does not change it).
* A worker SIGKILLed mid-run: its vs-run ends with it (parent-death signal), the scheduler runs the task again on
  another worker, and the result names the interrupted attempt's worker.
"""

from __future__ import annotations

import json
import os
import signal
import threading
import time
from pathlib import Path

import pytest

from vs_analysis.compare import compare, content
from vs_bringup import sweep as sw
from vs_interfaces.contract import TOPICS

distributed = pytest.importorskip("distributed")

pytestmark = [pytest.mark.graph, pytest.mark.slow]


def _sweep_file(tmp_path: Path, name: str, duration: float, seeds: list[int]) -> Path:
    f = tmp_path / f"{name}.yaml"
    f.write_text(
        f"name: {name}\nscenario: e1_step\nmff: hand\nset: {{duration: {duration}}}\nseeds: {seeds}\n"
        "report: [fitness_mean, estimates.invalid_fraction]\n"
    )
    return f


def _cluster():
    return distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None, silence_logs=40
    )


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    return True


def test_a_sweep_runs_unchanged_on_a_dask_cluster_and_on_the_local_pool(tmp_path):
    f = _sweep_file(tmp_path, "two", 2.0, [1, 2])
    with _cluster() as cluster:
        workers = set(cluster.scheduler_info["workers"])
        rc = sw.main([str(f), "--scheduler", cluster.scheduler_address, "--out", str(tmp_path / "dask"),
                      "--allow-dirty", "--retries", "0"])  # fmt: skip
    assert rc == 0
    doc = json.loads((tmp_path / "dask" / "two" / "sweep.json").read_text())
    assert doc["executor"].startswith(f"Dask scheduler {cluster.scheduler_address}, 2 workers, 2 slots")
    assert [r["name"] for r in doc["runs"]] == ["base-seed1", "base-seed2"]
    for r in doc["runs"]:
        assert r["exit_code"] == 0 and r["failure"] is None and r["attempts"] == 1, r
        assert r["host"]["worker"] in workers and r["host"]["hostname"] == os.uname().nodename
        assert r["run"]["git_commit"] == doc["expected_commit"] and r["run"]["seed"] == str(r["seed"])
        assert r["generations"] > 0 and (tmp_path / "dask" / "two" / r["name"] / "job.json").exists()
    summary = (tmp_path / "dask" / "two" / "summary.md").read_text()
    assert "| base | 2 | " in summary and "Dask scheduler" in summary

    assert sw.main([str(f), "--jobs", "2", "--out", str(tmp_path / "local"), "--allow-dirty"]) == 0
    local = json.loads((tmp_path / "local" / "two" / "sweep.json").read_text())
    assert local["executor"] == "local pool, 2 at once"
    assert all(r["host"]["worker"] == "local" for r in local["runs"])
    for name in ("base-seed1", "base-seed2"):
        report = compare(
            content(tmp_path / "dask" / "two" / name / "run.mcap"),
            content(tmp_path / "local" / "two" / name / "run.mcap"),
        )
        assert {TOPICS.pose_estimate, TOPICS.joint_command} <= set(report), sorted(report)
        for topic, r in report.items():
            assert r["common"] > 0 and r["differ"] == 0, (name, topic, r)


def test_a_worker_killed_mid_run_is_retried_on_another(tmp_path):
    f = _sweep_file(tmp_path, "kill", 6.0, [1])
    run_dir = tmp_path / "out" / "kill" / "base-seed1"
    rc: list[int] = []
    with _cluster() as cluster:
        th = threading.Thread(
            target=lambda: rc.append(
                sw.main(
                    [
                        str(f),
                        "--scheduler",
                        cluster.scheduler_address,
                        "--out",
                        str(tmp_path / "out"),
                        "--allow-dirty",
                        "--retries",
                        "0",
                    ]
                )  # fmt: skip
            ),
            daemon=True,
        )
        th.start()
        # mid-run: the first attempt's graph is up and recording
        deadline = time.monotonic() + 120
        first = None
        while time.monotonic() < deadline:
            a = json.loads((run_dir / "attempt.json").read_text()) if (run_dir / "attempt.json").exists() else {}
            if a.get("vs_run_pid") and (run_dir / "run.mcap").exists():
                first = a
                break
            time.sleep(0.2)
        assert first is not None, "the first attempt did not start recording"
        os.kill(first["pid"], signal.SIGKILL)  # the worker process, not the run
        deadline = time.monotonic() + 60
        while _alive(first["vs_run_pid"]) and time.monotonic() < deadline:
            time.sleep(0.2)
        assert not _alive(first["vs_run_pid"]), "the killed worker's vs-run outlived it"
        th.join(timeout=400)
        assert not th.is_alive()
    assert rc == [0]
    (run,) = json.loads((tmp_path / "out" / "kill" / "sweep.json").read_text())["runs"]
    assert run["exit_code"] == 0 and run["failure"] is None and run["failed_attempts"] == []
    (lost,) = run["interrupted_attempts"]
    assert lost["worker"] == first["worker"] and lost["pid"] == first["pid"]
    assert run["host"]["worker"] != first["worker"]
    assert Path(lost["log"]).exists()  # the interrupted attempt's log, kept beside the run
    job = json.loads((run_dir / "job.json").read_text())
    assert job["interrupted_attempts"] == run["interrupted_attempts"] and job["host"] == run["host"]
