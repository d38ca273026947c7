"""vs-run with the feed-forward modes (issue #14): the twist estimate travels in PoseEstimate, is recorded, and
vs-analyze compares it with the true twist; unknown modes are refused at start naming them.

These start the real suite (vs-sim, vs-recognition, vs-servo, vs-record) as processes through vs-run.
"""

import json

import pytest
from vs_run_cli import vs_run

from vs_interfaces.contract import TOPICS
from vs_testing import read_mcap_messages

pytestmark = [pytest.mark.graph, pytest.mark.slow]


def test_hand_target_goal_target_run_records_the_twist_and_analyses_it(tmp_path):
    out = tmp_path / "e2"
    r = vs_run(
        [
            "e2_dynamic",
            "--mff",
            "hand_target",
            "--feedforward",
            "goal_target",
            "--set",
            "duration=5.0",
            "--set",
            "nodes.servo.params.sinusoid_period=20.0",
            "--out",
            str(out),
        ]
    )
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
    est = read_mcap_messages(out / "run.mcap")[TOPICS.pose_estimate]
    # converged within the run and stayed so: counted from the first valid twist, since when the GA acquires the
    # marker (and so when the filter can start) depends on its seed
    first = next((i for i, m in enumerate(est) if m.target_twist_valid), None)
    assert first is not None and first > 0  # nothing before the filter has converged
    after = [m.target_twist_valid for m in est[first:]]
    assert len(after) >= 30 and sum(after) >= 0.9 * len(after), (first, len(est), sum(after))
    assert any(m.mff_target_applied for m in est) and not est[0].mff_target_applied
    assert all(len(m.target_twist_covariance) == 36 for m in est)
    fig = json.loads((out / "analysis" / "run_figures.json").read_text())
    tt = fig["target_twist"]
    assert tt["frames_compared"] > 0 and tt["rms_true"]["vx"] == 0.0  # E2: the marker is still
    assert tt["linear_error_mm_s"]["median"] < 20.0
    assert "target twist estimate" in r.stdout
    params = (out / "servo.params.yaml").read_text()
    assert "feedforward: goal_target" in params


@pytest.mark.parametrize(
    "args,text",
    [
        (["--mff", "sideways"], "--mff: invalid choice: 'sideways'"),
        (["--set", "mff=sideways"], "key 'mff' = 'sideways' is unknown"),
        (["--feedforward", "psychic"], "--feedforward: invalid choice: 'psychic'"),
    ],
)
def test_unknown_modes_are_refused_before_any_process(tmp_path, args, text):
    r = vs_run(["e1_step", *args, "--out", str(tmp_path / "o")], timeout=60)
    assert r.returncode == 2 and text in r.stderr, r.stderr
    assert not (tmp_path / "o").exists()


def test_unknown_feedforward_set_on_the_node_is_refused_before_any_process(tmp_path):
    """vs-run checks node parameters against the node's table at load (the node would refuse it too)."""
    r = vs_run(
        [
            "e1_step",
            "--set",
            "nodes.servo.params.feedforward=psychic",
            "--set",
            "duration=2.0",
            "--out",
            str(tmp_path / "o"),
        ],
        timeout=200,
    )
    assert r.returncode == 2, r.stderr
    assert "--set nodes.servo.params.feedforward=psychic" in r.stderr and "'psychic' is unknown" in r.stderr
    assert "none, goal, goal_target" in r.stderr and not (tmp_path / "o").exists()
