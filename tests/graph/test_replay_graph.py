"""vs-replay end to end: a short recorded E1 (the session's ``e1_short_run``: lockstep, MFF on, images recorded) played
into a fresh vs-recognition process. With the recorded settings the estimates are the recorded ones, message by
message; with another population it runs, the estimates differ and the figures are put side by side."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from vs_analysis import load_recording
from vs_analysis.compare import compare, content
from vs_bringup import pdeathsig
from vs_interfaces.contract import TOPICS

pytestmark = [pytest.mark.graph, pytest.mark.slow]

VS_REPLAY = str(Path(sys.executable).parent / "vs-replay")
POSE = {TOPICS.pose_estimate}


def vs_replay(args: list[str], timeout: float = 400) -> subprocess.CompletedProcess[str]:
    return subprocess.run(pdeathsig.wrap([VS_REPLAY, *args]), capture_output=True, text=True, timeout=timeout)


def _recorded(e1_short_run) -> Path:
    out, r = e1_short_run
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
    return out / "run.mcap"


def test_a_replay_with_the_recorded_settings_gives_the_recorded_estimates(e1_short_run, tmp_path):
    recorded = _recorded(e1_short_run)
    r = vs_replay([str(recorded), "--out", str(tmp_path / "same")])
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
    replayed = tmp_path / "same" / "replay.mcap"
    cmp = compare(content(recorded, POSE), content(replayed, POSE))[TOPICS.pose_estimate]
    assert cmp["frames_a"] >= 60  # ~90 frames in 3 s
    assert cmp["frames_b"] == cmp["frames_a"] == cmp["common"], cmp  # every recorded frame answered once
    assert cmp["differ"] == 0, cmp  # message for message (processing_time, dropped_frames blanked)
    assert "estimates: identical to the recorded ones" in r.stdout
    doc = json.loads((tmp_path / "same" / "replay_figures.json").read_text())["figures"]
    assert doc["estimates_identical"] is True and doc["overrides"] == {}
    # the ground truth went into the replay's recording: the recognition error of the replayed estimates
    orig, rep = doc["original"]["recognition"], doc["replayed"]["recognition"]
    assert rep["frames_compared"] == orig["frames_compared"] > 0
    assert rep["position_error_mm"] == orig["position_error_mm"]
    # the replay's recording says what ran
    run = load_recording(replayed, topics=POSE).run_info
    assert run["replay_of"] == str(recorded) and run["parameters"]["recognition"]["seed"] == 1


def test_a_replay_with_another_population_runs_and_puts_the_figures_side_by_side(e1_short_run, tmp_path):
    recorded = _recorded(e1_short_run)
    r = vs_replay([str(recorded), "--out", str(tmp_path / "p50"), "--set", "nodes.recognition.params.population=50"])
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
    doc = json.loads((tmp_path / "p50" / "replay_figures.json").read_text())["figures"]
    assert doc["overrides"] == {"population": 50} and doc["recogniser_params"]["population"] == 50
    assert doc["estimates_identical"] is False and doc["estimates_compared"]["differ"] > 0
    assert doc["estimates_compared"]["frames_b"] == doc["estimates_compared"]["frames_a"]  # one answer per frame
    rows = {row["key"]: row for row in doc["side_by_side"]}
    for key in ("fitness_mean", "estimates.invalid_fraction", "recognition.position_error_mm.median"):
        assert isinstance(rows[key]["original"], float) and isinstance(rows[key]["replay"], float), rows[key]
    assert rows["fitness_mean"]["original"] == doc["original"]["fitness_mean"]
    assert rows["fitness_mean"]["replay"] == doc["replayed"]["fitness_mean"]
    assert "F̄" in r.stdout and "DIFFER from the recorded ones" in r.stdout
    run = load_recording(tmp_path / "p50" / "replay.mcap", topics=POSE).run_info
    assert run["parameters"]["recognition"]["population"] == 50
