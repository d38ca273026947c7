"""Respawn without loss (issue #31): vs-servo, vs-mobile-target and the recorder, each SIGKILLed mid-run through
vs-run with ``respawn: true`` (vs-recognition's: test_reliability_faults.py), and a recorder whose disk fills.

* servo: vs-run lets the lockstep sim run ``RESPAWN_SETTLE_S`` on (its watchdog: q̇_d = 0) before it holds for
  the respawn: in the recording every joint is at rest within REST_WITHIN_S of the last command before the kill;
  commands flow again after the respawn to the end; the frames between show as frames without a command; the
  respawn is in vs-run's output and vs_run.json.
* mobile target: the new node replays its world from t = 0 to the clock it first receives: the marker pose it
  publishes continues the old one's (no jump), estimates and commands flow again.
* recorder: the new recorder writes run.1.mcap; load_recording(run.mcap) reads both parts in order, says so
  and shows the outage as missing frame stamps; the control loop is undisturbed.
* full disk: the recording's file lies on a small tmpfs (a size-limited mount; the run's folder and logs
  elsewhere): the recorder stops with one error line (no traceback), exit status WRITE_FAILED_EXIT; vs-run
  fails saying why; the file is readable up to its last complete chunk.
"""

from __future__ import annotations

import json
import signal
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest
import yaml
from test_reliability_faults import REST, REST_WITHIN_S, VsRun, missed_commands, time_to_rest

from vs_analysis import load_recording
from vs_bringup import scenario as sc
from vs_bringup.run import RESPAWN_SETTLE_S
from vs_interfaces.contract import TOPICS
from vs_interfaces.conversions import stamp_to_ns
from vs_interfaces.mcap_core import TolerantReader
from vs_testing import read_mcap_messages

pytestmark = [pytest.mark.graph, pytest.mark.slow]

S = 1_000_000_000
FRAME_NS = S // 30
LOCKSTEP_TIMEOUT_S = 0.3  # wall s the sim waits for an answer before stepping on with q̇_d = 0
SERVO_RUN_S = 10.0  # sim s: the GA acquires the marker after 0-4 s; a second of frames after the respawn at least
KILL_AT_S = 1.5  # sim s: the servo is killed at the first TRACKING after this (E1's arm moves fast then)


def scenario(tmp_path: Path, name: str, duration: float, sim_params: dict | None = None, **changes) -> Path:
    """A built-in scenario with ``duration``, a short lockstep_timeout (and ``sim_params``) and ``changes`` (node
    or 'record' -> keys to update), written to tmp_path."""
    s = yaml.safe_load(sc.resolve_path(name).read_text())
    s["duration"] = duration
    sim = next(n for n, sp in s["nodes"].items() if sp["executable"] == "vs-sim")
    s["nodes"][sim].setdefault("params", {}).update(lockstep_timeout=LOCKSTEP_TIMEOUT_S, **(sim_params or {}))
    for key, upd in changes.items():
        (s.setdefault("record", {}) if key == "record" else s["nodes"][key]).update(upd)
    path = tmp_path / f"{name}.yaml"
    path.write_text(yaml.safe_dump(s))
    return path


def wait_tracking(run: VsRun, t_min: float, timeout: float = 300) -> float:
    """Until vs-run's progress line shows the servo TRACKING at sim time >= ``t_min`` (the arm moves then: the
    GA has acquired the marker); that sim time."""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if run.proc.poll() is not None:
            raise AssertionError(f"vs-run ended early:\n{run.text()[-3000:]}")
        for _, line in reversed(run.lines):
            if line.startswith("[vs-run] t="):
                t = float(line.split("t=")[1].split("/")[0])
                if t >= t_min and "TRACKING" in line:
                    return t
                break
        time.sleep(0.05)
    raise AssertionError(f"the servo was not TRACKING after {t_min} s of sim time:\n{run.text()[-3000:]}")


def kill(run: VsRun, exe: str) -> int:
    proc = run.child(exe)
    assert proc is not None, f"no {exe} process"
    proc.send_signal(signal.SIGKILL)
    return proc.pid


def stamps(msgs: dict, topic: str) -> np.ndarray:
    return np.array(sorted({stamp_to_ns(m.header.stamp) for m in msgs.get(topic, [])}), dtype=np.int64)


def respawns(out: Path) -> list[dict]:
    return json.loads((out / "vs_run.json").read_text())["respawns"]


def test_vs_run_respawns_a_killed_servo_once_the_arm_is_at_rest(tmp_path):
    respawn = {"respawn": True, "respawn_delay": 0.5, "max_respawns": 2}
    # the joint states at the physics' 120 Hz: the time to rest is measured to 1/120 s, not to a frame
    path = scenario(tmp_path, "e1_step", SERVO_RUN_S, sim_params={"joint_state_rate": 120.0}, servo=respawn)
    out = tmp_path / "run"
    run = VsRun([str(path), "--progress-interval", "0.2"], out)
    t_kill = wait_tracking(run, KILL_AT_S)
    kill(run, "vs-servo")
    rc = run.wait(timeout=400)
    text = run.text()
    assert rc == 0, text[-4000:]
    assert "servo exited with code -9; respawning (1/2)" in text and "servo respawned" in text, text[-4000:]
    msgs = read_mcap_messages(out / "run.mcap")
    cmds = stamps(msgs, TOPICS.joint_command)
    frames = stamps(msgs, TOPICS.frame_joint_states)
    # the outage: the longest run of frames without a command
    i = int(np.argmax(np.diff(cmds)))
    t_fault, t_back = int(cmds[i]), int(cmds[i + 1])
    unanswered = frames[(frames > t_fault) & (frames < t_back)]
    print(
        f"servo respawn: last command {t_fault * 1e-9:.3f} s, next {t_back * 1e-9:.3f} s sim: "
        f"{len(unanswered)} frames without a command"
    )
    assert t_kill - 0.1 <= t_fault * 1e-9 <= t_kill + 1.0, (t_kill, t_fault)
    assert (t_back - t_fault) * 1e-9 >= RESPAWN_SETTLE_S, "the sim held before the arm could come to rest"
    assert len(unanswered) >= RESPAWN_SETTLE_S * 30 - 1, "the outage is not visible as frames without a command"
    # the arm at rest within the bound after the last command, before the new servo took over: vs-run holds the
    # sim RESPAWN_SETTLE_S after the death and starts the new servo after that, so no command applies before
    # t_fault + RESPAWN_SETTLE_S (the new servo's first commands may be published before the recorder has matched
    # it: then they are counted in the recording's 'lost', and t_back is later than the first one applied)
    js = msgs[TOPICS.joint_states]
    t_js = np.array([stamp_to_ns(m.header.stamp) for m in js])
    qd = np.array([list(m.velocity) for m in js])
    before = t_js < min(t_back, t_fault + int(RESPAWN_SETTLE_S * S))
    near = np.abs(t_js - t_fault) < 0.05 * S
    moving = float(np.abs(qd[near]).max())
    rest = time_to_rest(t_js[before], qd[before], t_fault)
    print(f"|q̇|max at the fault {moving:.3f} rad/s; at rest {rest} s after the last command")
    assert moving > 3 * REST, "the arm was not moving at the fault: nothing measured"
    assert rest is not None and rest <= REST_WITHIN_S, f"arm at rest only after {rest} s"
    # commands flow again: every frame from the new servo's first command on is answered, to the end
    after = frames[frames >= t_back]
    assert len(after) >= 30 and set(after.tolist()) <= set(cmds.tolist()), "frames unanswered after the respawn"
    assert frames[-1] * 1e-9 >= SERVO_RUN_S - 0.05
    [r] = respawns(out)
    assert r["node"] == "servo" and r["exit_code"] == -9 and t_kill - 0.1 <= r["sim_time_s"] <= t_back * 1e-9


def test_vs_run_respawns_a_killed_mobile_target_which_continues_the_motion(tmp_path):
    s = yaml.safe_load(sc.resolve_path("e3_moving_target").read_text())
    params = dict(s["nodes"]["mobile"]["params"], start_delay=0.5, turn_period=4.0)
    mobile = {"respawn": True, "respawn_delay": 0.5, "max_respawns": 2, "params": params}
    path = scenario(tmp_path, "e3_moving_target", 5.0, mobile=mobile, record={"images": "off"})
    out = tmp_path / "run"
    run = VsRun([str(path), "--progress-interval", "0.2"], out)
    run.wait_sim_time(2.0)
    kill(run, "vs-mobile-target")
    rc = run.wait(timeout=400)
    text = run.text()
    assert rc == 0, text[-4000:]
    assert "mobile exited with code -9; respawning (1/2)" in text and "mobile respawned" in text, text[-4000:]
    msgs = read_mcap_messages(out / "run.mcap")
    [r] = respawns(out)
    t_resp = r["sim_time_s"]
    # the robot's heading (ground truth ʷT_R, yaw) against the profile θ_d(t) (Eq. 21): a robot that started
    # again from its initial pose would be off by θ_d at the respawn (up to the amplitude) from then on
    gt = msgs[TOPICS.gt_w_T_r]
    t = np.array([stamp_to_ns(m.header.stamp) for m in gt]) * 1e-9
    heading = np.array([2 * np.arctan2(m.pose.orientation.z, m.pose.orientation.w) for m in gt])
    amp, period, delay = np.radians(params["turn_amplitude_deg"]), params["turn_period"], params["start_delay"]
    err = np.abs(heading - np.where(t > delay, amp * np.sin(2 * np.pi * (t - delay) / period), 0.0))
    before, after = err[t < t_resp], err[t > t_resp]
    print(
        f"mobile respawn at {t_resp:.2f} s sim: heading off the profile by at most {before.max():.4f} rad before, "
        f"{after.max():.4f} rad after (amplitude {amp:.4f} rad)"
    )
    assert t_resp > delay + 1.0 and len(after) > 30, "the kill must land while the robot turns"
    assert after.max() <= 2 * before.max(), "the respawned target does not continue the old one's motion"
    cmds = stamps(msgs, TOPICS.joint_command)
    est = stamps(msgs, TOPICS.pose_estimate)
    assert (cmds > (t_resp + 0.5) * S).sum() > 30 and (est > (t_resp + 0.5) * S).sum() > 30, "the loop did not resume"


def test_vs_run_respawns_the_recorder_into_a_second_part_read_whole(tmp_path):
    path = scenario(tmp_path, "e1_step", 5.0, record={"respawn": True, "respawn_delay": 0.5, "max_respawns": 2})
    out = tmp_path / "run"
    run = VsRun([str(path), "--progress-interval", "0.2"], out)
    run.wait_sim_time(2.0)
    kill(run, "vs-record")
    rc = run.wait(timeout=400)
    text = run.text()
    assert rc == 0, text[-4000:]
    assert "recorder exited with code -9; respawning (1/2)" in text and "run.1.mcap" in text, text[-4000:]
    first, second = out / "run.mcap", out / "run.1.mcap"
    assert first.is_file() and second.is_file() and not (out / "run.2.mcap").exists()
    rec = load_recording(first)
    assert rec.parts == [first, second] and rec.truncated  # the killed recorder's part has no footer
    assert any("split in 2 parts" in w for w in rec.warnings), rec.warnings
    assert rec.metadata["run"]["scenario"] == "e1_step"
    frames = np.unique(rec.stream(TOPICS.frame_joint_states).stamps)
    steps = np.round(np.diff(frames) / FRAME_NS).astype(int)
    gaps = steps[steps > 1]
    print(f"recorder respawn: {len(frames)} frames recorded, outage {gaps.tolist()} frames")
    assert len(gaps) == 1, f"the outage should be one gap in the frame stamps: {steps.tolist()}"
    assert frames[0] == 0 and frames[-1] * 1e-9 >= 5.0 - 0.05, "a part lacks the run's start or end"
    reader = TolerantReader(second)
    list(reader.messages())
    assert reader.metadata["run"]["recording_part"] == "1" and not reader.truncated
    [r] = respawns(out)
    assert r["node"] == "recorder" and r["exit_code"] == -9
    assert json.loads((out / "vs_run.json").read_text())["recording_parts"] == ["run.mcap", "run.1.mcap"]
    missed = missed_commands((out / "logs" / "sim.log").read_text())
    assert missed == 0, f"the recorder's respawn disturbed the control loop: {missed} frames unanswered"


@pytest.fixture
def small_disk(tmp_path):
    """A 4 MB tmpfs (a real filesystem that fills); skipped where mounting is refused."""
    mnt = tmp_path / "small"
    mnt.mkdir()
    r = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=4m", "tmpfs", str(mnt)], capture_output=True, text=True)
    if r.returncode != 0:
        pytest.skip(f"cannot mount a size-limited tmpfs here: {r.stderr.strip()}")
    try:
        yield mnt
    finally:
        for _ in range(20):
            if subprocess.run(["umount", str(mnt)], capture_output=True).returncode == 0:
                break
            time.sleep(0.5)


def test_a_full_disk_stops_the_recorder_cleanly_and_vs_run_says_why(tmp_path, small_disk):
    out = tmp_path / "run"
    out.mkdir()
    (out / "run.mcap").symlink_to(small_disk / "run.mcap")  # the recording on the small disk, the logs not
    run = VsRun(
        ["e1_step", "--set", "duration=30", "--set", f"nodes.sim.params.lockstep_timeout={LOCKSTEP_TIMEOUT_S}"], out
    )
    rc = run.wait(timeout=400)
    text = run.text()
    assert rc == 1, text[-4000:]
    failed = next((line for line in text.splitlines() if "FAILED:" in line), "")
    assert "the recorder stopped: cannot write" in failed and "No space left on device (ENOSPC)" in failed, text[-3000:]
    assert "MB free on its filesystem" in failed and "recorder.log" in failed, failed
    log = (out / "logs" / "recorder.log").read_text()
    assert log.count("stopped recording:") == 1 and "Traceback" not in log, log[-3000:]
    reader = TolerantReader(small_disk / "run.mcap")
    n = sum(1 for _ in reader.messages())
    print(f"full disk: {failed}; {n} messages readable")
    assert reader.truncated and n > 0


def test_vs_run_respawns_a_killed_sim_which_goes_on_from_its_last_frame(tmp_path):
    """The new sim resumes from sim_state.json (its predecessor's last frame): the clock goes on from there (not
    from 0), the arm is where it was, the loop answers again and the run reaches its duration."""
    path = scenario(tmp_path, "e1_step", 5.0, sim={"respawn": True, "respawn_delay": 0.5, "max_respawns": 2})
    out = tmp_path / "run"
    run = VsRun([str(path), "--progress-interval", "0.2"], out)
    run.wait_sim_time(2.0)
    kill(run, "vs-sim")
    rc = run.wait(timeout=400)
    text = run.text()
    assert rc == 0, text[-4000:]
    assert "sim exited with code -9; respawning (1/2)" in text and "sim respawned" in text, text[-4000:]
    new_log = (out / "logs" / "sim.log").read_text()
    assert "resuming from" in new_log and (out / "logs" / "sim.1.log").is_file(), new_log[-2000:]
    msgs = read_mcap_messages(out / "run.mcap")
    clock = np.array([stamp_to_ns(m.clock) for m in msgs[TOPICS.clock]])
    back = np.diff(clock)
    [r] = respawns(out)
    print(f"sim respawn at {r['sim_time_s']} s sim: the clock stepped back by {-back.min() * 1e-9:.4f} s at most")
    # the clock goes on from the last frame rendered: back by one frame at most (the old sim may have stepped to
    # the next one before the kill), never to 0
    assert back.min() >= -(FRAME_NS + 1) and (back < 0).sum() <= 1, "the clock restarted"
    assert clock.max() * 1e-9 >= 5.0 - 0.05 and r["node"] == "sim" and r["sim_time_s"] >= 2.0
    # the arm where it was: the frame the new sim goes on from is in the recording twice (the old sim's and the
    # new one's), with the same joint positions (a sim started again from q_start would differ by far more)
    by_stamp: dict[int, list] = {}
    for m in msgs[TOPICS.frame_joint_states]:
        by_stamp.setdefault(stamp_to_ns(m.header.stamp), []).append(np.array(m.position))
    twice = {t: v for t, v in by_stamp.items() if len(v) > 1}
    print(f"frames recorded twice: { {round(t * 1e-9, 4): len(v) for t, v in twice.items()} }")
    assert len(twice) == 1, "the resumed frame should be the one frame published twice"
    [(t_again, qs)] = twice.items()
    assert abs(t_again * 1e-9 - r["sim_time_s"]) <= 0.1 and np.abs(qs[0] - qs[-1]).max() < 1e-9, (t_again, qs)
    cmds = stamps(msgs, TOPICS.joint_command)
    assert (cmds > r["sim_time_s"] * S + 0.5 * S).sum() > 30, "the loop did not answer the resumed sim"
