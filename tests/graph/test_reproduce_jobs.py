"""vs-run reproduce --jobs: a lockstep run records the same messages alone and beside another run (each vs-run
leases its own ROS domain), so the reproduction's results do not depend on --jobs (issue #18, item 6).

Three short E1 runs of the same condition and seed through the reproduction's runner (``run_jobs``): one alone,
then two at once. The two at once must really overlap in time and use different domains; every topic of the
lone run's recording must be identical, message by message, to the one beside the other run
(scripts/compare_recordings.py: wall-clock fields blanked, the frames both hold compared).
"""

from __future__ import annotations

import importlib.util
import re
from pathlib import Path

import pytest

from vs_bringup import reproduce as rp
from vs_interfaces.contract import TOPICS

pytestmark = [pytest.mark.graph, pytest.mark.slow]

REPO = Path(__file__).resolve().parents[2]


def _compare_module():
    spec = importlib.util.spec_from_file_location("compare_recordings", REPO / "scripts" / "compare_recordings.py")
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _job(tmp_path: Path, name: str) -> rp.Job:
    cond = next(c for c in rp.conditions(["paper"], {"e1"}) if c.variant == "mff")
    out = tmp_path / name
    argv = [a for a in cond.argv(1, out, ("duration=2.0",)) if a != "--quiet"]  # keep the domain line in the log
    return rp.Job(cond, 1, out, argv)


def _domain(job: rp.Job) -> int:
    m = re.search(r"ROS_DOMAIN_ID=(\d+)", (job.out / "vs-run.log").read_text())
    assert m, (job.out / "vs-run.log").read_text()[-2000:]
    return int(m.group(1))


def test_a_run_records_the_same_messages_alone_and_beside_another(tmp_path):
    alone = rp.run_jobs([_job(tmp_path, "alone")], 1)
    pair = rp.run_jobs([_job(tmp_path, "beside_a"), _job(tmp_path, "beside_b")], 2)
    for j in alone + pair:
        assert j.code == 0, (j.out / "vs-run.log").read_text()[-3000:]
    a, b = pair
    # they ran at the same time, each in its own graph
    assert a.t0 < b.t0 + b.wall_s and b.t0 < a.t0 + a.wall_s
    assert _domain(a) != _domain(b)
    cmp = _compare_module()
    lone = cmp.content(str(alone[0].out / "run.mcap"))
    for j in pair:
        report = cmp.compare(lone, cmp.content(str(j.out / "run.mcap")))
        assert {TOPICS.clock, TOPICS.pose_estimate, TOPICS.joint_command} <= set(report), sorted(report)
        for topic, r in report.items():
            assert r["common"] > 0 and r["differ"] == 0, (j.out.name, topic, r)
