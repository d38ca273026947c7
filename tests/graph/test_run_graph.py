"""vs-run end to end: a short E1 runs and is recorded; failures, Ctrl-C and bad scenarios are handled.

These start the real suite (vs-sim, vs-recognition, vs-servo, vs-record) as processes through vs-run.
"""

import os
import signal
import subprocess
import time

import psutil
import pytest
from vs_run_cli import E1_SHORT, VS_RUN, vs_run

from vs_bringup import pdeathsig
from vs_bringup.graph import fastdds_shm_files, leaked_shm_files
from vs_interfaces.contract import TOPICS
from vs_testing import read_mcap_messages

pytestmark = [pytest.mark.graph, pytest.mark.slow]


def test_short_e1_runs_records_and_analyses(e1_short_run):
    out, r = e1_short_run
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
    mcap = out / "run.mcap"
    msgs = read_mcap_messages(mcap)  # an independent reader (rosbags' AnyReader) decodes every topic
    for topic in (
        TOPICS.clock,
        TOPICS.joint_states,
        TOPICS.frame_joint_states,
        TOPICS.joint_command,
        TOPICS.pose_estimate,
        TOPICS.servo_status,
        TOPICS.gt_w_T_c,
        TOPICS.gt_c_T_m,
        TOPICS.left_info,
    ):
        assert msgs.get(topic), f"{topic} missing from the recording"
    est = msgs[TOPICS.pose_estimate]
    assert est[-1].generation >= 60  # ~90 frames in 3 s, one generation each
    assert msgs[TOPICS.servo_status][-1].joint_names[0] == "S1"
    # every frame was answered (lockstep): pose estimates and commands for the frames
    frames = {(m.header.stamp.sec, m.header.stamp.nanosec) for m in msgs[TOPICS.left_info]}
    answered = {(m.header.stamp.sec, m.header.stamp.nanosec) for m in msgs[TOPICS.joint_command]}
    assert len(frames - answered) <= 1  # the last frame may be cut by the stop
    assert "analysis written to" in r.stdout
    assert (out / "analysis" / "run_figures.json").exists()
    assert (out / "logs" / "sim.log").exists() and (out / "logs" / "recognition.log").exists()


def test_broken_scenario_is_refused_before_any_process(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: bad\nduration: 2\nnodes:\n  sim: {executable: vs-sim, parms: {}}\n")
    before = {p.pid for p in psutil.process_iter()}
    r = vs_run([str(bad), "--out", str(tmp_path / "o")], timeout=60)
    assert r.returncode == 2
    assert "unknown key 'nodes.sim.parms'" in r.stderr and str(bad) in r.stderr
    assert not (tmp_path / "o").exists()
    # no node of this run was started (nodes get --params-file under the run's --out directory); other vs-*
    # processes on a shared machine are not this run's
    new = {p.pid for p in psutil.process_iter()} - before

    def ours(pid):
        try:
            return str(tmp_path) in " ".join(psutil.Process(pid).cmdline())
        except psutil.Error:
            return False

    assert not [p for p in new if ours(p)]


def _start(args, out):
    return subprocess.Popen(
        pdeathsig.wrap([VS_RUN, *args, "--out", str(out)]),  # exec: the same pid; a killed pytest takes it along
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
    )


def _node_processes(proc) -> dict[psutil.Process, str]:
    """vs-run's live descendants and their command lines. A short-lived helper (``fastdds shm clean``) can be a
    zombie or gone between listing and reading it: it is skipped, not an error."""
    kids = {}
    for k in psutil.Process(proc.pid).children(recursive=True):
        try:
            if k.status() != psutil.STATUS_ZOMBIE:
                kids[k] = " ".join(k.cmdline())
        except psutil.Error:
            continue
    return kids


def _gone(k: psutil.Process) -> bool:
    """The process has exited (a zombie awaiting its parent's wait counts as exited)."""
    try:
        return not k.is_running() or k.status() == psutil.STATUS_ZOMBIE
    except psutil.NoSuchProcess:
        return True


def _wait_for_progress(proc, out, timeout=180):
    """Wait until the recording has grown (the loop runs); return the run's node processes."""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if proc.poll() is not None:
            raise AssertionError(f"vs-run ended early: {proc.communicate()}")
        kids = _node_processes(proc)
        mcap = out / "run.mcap"
        started = any("vs-sim" in line for line in kids.values())
        if len(kids) >= 4 and mcap.exists() and mcap.stat().st_size > 30_000 and started:
            return kids
        time.sleep(0.5)
    raise AssertionError("the run did not start within the timeout")


def test_killed_node_stops_the_run_and_is_named(tmp_path):
    out = tmp_path / "kill"
    before_shm = fastdds_shm_files()
    proc = _start(["e1_step", "--set", "duration=60"], out)
    kids = _wait_for_progress(proc, out)
    victim = next(k for k, line in kids.items() if "vs-recognition" in line)
    t_kill = time.monotonic()
    victim.send_signal(signal.SIGKILL)
    stdout, stderr = proc.communicate(timeout=120)
    assert proc.returncode == 1, stdout[-2000:] + stderr[-2000:]
    assert "node 'recognition' died" in stderr and "recognition.log" in stderr
    assert time.monotonic() - t_kill < 60
    for k in kids:
        assert _gone(k), kids[k]
    # the MCAP written so far is readable (the recorder was stopped cleanly afterwards)
    msgs = read_mcap_messages(out / "run.mcap")
    assert msgs[TOPICS.pose_estimate]
    assert leaked_shm_files(before_shm) == set()


def test_ctrl_c_leaves_no_process_and_no_shm(tmp_path):
    out = tmp_path / "int"
    before_shm = fastdds_shm_files()
    proc = _start(["e1_step", "--set", "duration=60"], out)
    kids = _wait_for_progress(proc, out)
    os.kill(proc.pid, signal.SIGINT)
    stdout, stderr = proc.communicate(timeout=120)
    assert proc.returncode == 130, stdout[-2000:] + stderr[-2000:]
    for k in kids:
        assert _gone(k), kids[k]
    assert leaked_shm_files(before_shm) == set()
    assert (out / "run.mcap").exists()


DETERMINISTIC = (
    TOPICS.joint_states,
    TOPICS.frame_joint_states,
    TOPICS.joint_command,
    TOPICS.pose_estimate,
    TOPICS.servo_status,
    TOPICS.gt_w_T_c,
    TOPICS.gt_c_T_m,
    TOPICS.servo_active_goal,
)


def _content(mcap):
    """Per topic, {header stamp: message} with wall-clock fields blanked (processing time, drop count); a frame
    re-published at start-up keeps its first copy."""
    from mcap_ros2.decoder import DecoderFactory

    from vs_interfaces.mcap_core import TolerantReader

    factory, out = DecoderFactory(), {}
    for schema, channel, message in TolerantReader(mcap).messages():
        if channel.topic not in DETERMINISTIC:
            continue
        m = factory.decoder_for("cdr", schema)(message.data)
        if channel.topic == TOPICS.pose_estimate:
            m.processing_time, m.dropped_frames = 0.0, 0
        stamp = m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec
        out.setdefault(channel.topic, {}).setdefault(stamp, repr(m))
    return out


def test_lockstep_runs_are_reproducible(e1_short_run, tmp_path):
    """Same scenario and seed in lockstep -> the same recorded messages (apart from wall-clock fields): the
    session's short E1 (E1_SHORT, whose lockstep_timeout is far beyond any answer time: with the default 1 s a
    slow answer on a loaded machine made the sim proceed with q̇_d = 0 and the runs differ) and this test's own
    run of the same command."""
    first, r = e1_short_run
    assert r.returncode == 0, r.stderr[-3000:]
    second = tmp_path / "r1"
    r = vs_run([*E1_SHORT, "--out", str(second), "--quiet"])
    assert r.returncode == 0, r.stderr[-3000:]
    a, b = _content(first / "run.mcap"), _content(second / "run.mcap")
    for topic in DETERMINISTIC:
        assert a.get(topic) and b.get(topic), f"{topic} not recorded"
        # vs-run releases the sim only once the recorder has matched every publisher, and the sim stops itself
        # at the duration: both recordings hold every frame, message for message
        only_a, only_b = sorted(set(a[topic]) - set(b[topic])), sorted(set(b[topic]) - set(a[topic]))
        assert not only_a and not only_b, (
            f"{topic}: frames only in run 1 {[t * 1e-9 for t in only_a[:5]]}, "
            f"only in run 2 {[t * 1e-9 for t in only_b[:5]]}"
        )
        diff = [t for t in sorted(a[topic]) if a[topic][t] != b[topic][t]]
        assert not diff, f"{topic} differs between two identical lockstep runs at {diff[0] * 1e-9:.4f} s"
    for out in (first, second):
        lost = _metadata(out / "run.mcap", "lost")
        assert lost.get("total") == "0", f"the recorder lost messages: {lost}"
        assert "missed commands 0," in (out / "logs" / "sim.log").read_text()


def test_physics_stepped_during_the_answer_records_the_same_messages(e1_short_run, tmp_path):
    """vs-sim's lockstep_overlap (the default: after frame k it steps the physics up to t_k + command_latency while
    the command is computed) against the serial schedule (the whole frame after the command arrives): the same
    messages on every deterministic topic, the images too, frame for frame -- and the joint states at 120 Hz, the
    samples the overlap steps before the command arrives among them."""
    first, r = e1_short_run
    assert r.returncode == 0, r.stderr[-3000:]
    runs = {}
    for overlap in (True, False):
        out = tmp_path / f"overlap_{overlap}"
        sets = ["--set", f"nodes.sim.params.lockstep_overlap={str(overlap).lower()}"]
        sets += ["--set", "nodes.sim.params.joint_state_rate=120"]
        r = vs_run([*E1_SHORT, *sets, "--out", str(out), "--quiet"])
        assert r.returncode == 0, r.stderr[-3000:]
        runs[overlap] = {**_content(out / "run.mcap"), **_image_digests(out / "run.mcap")}
    a, b = runs[True], runs[False]
    for topic in (*DETERMINISTIC, TOPICS.left_image, TOPICS.right_image):
        assert a.get(topic) and b.get(topic), f"{topic} not recorded"
        assert set(a[topic]) == set(b[topic]), f"{topic}: different frames"
        diff = [t for t in sorted(a[topic]) if a[topic][t] != b[topic][t]]
        assert not diff, f"{topic} differs between the overlapped and the serial schedule at {diff[0] * 1e-9:.4f} s"
    assert len(a[TOPICS.joint_states]) >= 3.5 * len(a[TOPICS.frame_joint_states])  # 120 Hz: 4 samples a frame


def _image_digests(mcap) -> dict[str, dict[int, str]]:
    """Per image topic, {header stamp: SHA-1 of the serialized message} (the first copy of a re-published frame)."""
    import hashlib

    from mcap.reader import make_reader

    out: dict[str, dict[int, str]] = {}
    with open(mcap, "rb") as f:
        for _s, channel, message in make_reader(f).iter_messages(topics=[TOPICS.left_image, TOPICS.right_image]):
            sec, nanosec = int.from_bytes(message.data[4:8], "little"), int.from_bytes(message.data[8:12], "little")
            digest = hashlib.sha1(message.data).hexdigest()
            out.setdefault(channel.topic, {}).setdefault(sec * 1_000_000_000 + nanosec, digest)
    return out


def _metadata(mcap, name: str) -> dict:
    from mcap.reader import make_reader

    with open(mcap, "rb") as f:
        return next((dict(m.metadata) for m in make_reader(f).iter_metadata() if m.name == name), {})


def test_realtime_run_reports_what_its_recording_lacks(tmp_path):
    """Realtime (#17 item 2): the recorder stores what it never received in the MCAP's ``lost`` metadata, and
    vs-run's analysis reports it with the frames that have no estimate or command -- counts that agree with an
    independent count over the recording. Nothing here forces a loss (the counts may be 0): the test checks that
    what is reported is what the file holds."""
    import json

    out = tmp_path / "rt"
    r = vs_run(["e1_step", "--set", "duration=3.0", "--set", "clock_mode=realtime", "--out", str(out)])
    assert r.returncode == 0, r.stderr[-3000:]
    lost = _metadata(out / "run.mcap", "lost")
    assert "total" in lost, f"no 'lost' record in a realtime recording: {lost}"
    fig = json.loads((out / "analysis" / "run_figures.json").read_text())
    rec = fig["recording"]
    assert rec["lost_total"] == int(lost["total"])
    msgs = read_mcap_messages(out / "run.mcap")

    def stamps(topic):
        return {m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec for m in msgs.get(topic, [])}

    frames = stamps(TOPICS.left_info)
    assert len(frames) >= 30, f"{len(frames)} frames recorded in 3 s of realtime"
    assert rec["frames_without_estimate"] == len(frames - stamps(TOPICS.pose_estimate))
    assert rec["frames_without_command"] == len(frames - stamps(TOPICS.joint_command))
    # vs-run's summary and the analysis' report say the same, zeros included
    assert (
        f"recording: messages the recorder lost {rec['lost_total']}; of {len(frames)} recorded frames, without an "
        f"estimate {rec['frames_without_estimate']}, without a command {rec['frames_without_command']}" in r.stdout
    ), r.stdout[-3000:]
    for key, what in (("frames_without_estimate", "estimate"), ("frames_without_command", "command")):
        said = f"{rec[key]} of {len(frames)} recorded frames have no {what} in the recording"
        assert (said in r.stdout) == (rec[key] > 0), (key, rec[key])
    report = (out / "analysis" / "run_summary.md").read_text()
    assert f"- messages the recorder lost: {rec['lost_total']}" in report
    assert (
        f"- recorded frames without an estimate: {rec['frames_without_estimate']}, without a command: "
        f"{rec['frames_without_command']}" in report
    )


def test_a_run_on_the_paper_rig_changes_the_images_not_what_the_nodes_are_told(e1_short_run, tmp_path):
    """``--set rig=paper`` (vs_sim.rig): the same E1 as the session's short one, every frame answered; the camera
    infos and the ground truth of frame 0 are the ideal run's, its images are not (the rig's errors are the
    renderer's only), and the recorded frame joint states are whole encoder counts."""
    import numpy as np

    from vs_sim.params import RIG_PAPER

    first, r = e1_short_run
    assert r.returncode == 0, r.stderr[-3000:]
    out = tmp_path / "rig"
    r = vs_run([*E1_SHORT, "--set", "rig=paper", "--out", str(out), "--quiet"])
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
    ideal, paper = read_mcap_messages(first / "run.mcap"), read_mcap_messages(out / "run.mcap")
    for topic in (TOPICS.left_info, TOPICS.right_info):
        assert list(paper[topic][0].p) == list(ideal[topic][0].p) and list(paper[topic][0].k) == list(ideal[topic][0].k)
    gt_i, gt_p = ideal[TOPICS.gt_c_T_m][0].pose, paper[TOPICS.gt_c_T_m][0].pose
    assert (gt_i.position.x, gt_i.position.y, gt_i.position.z) == (gt_p.position.x, gt_p.position.y, gt_p.position.z)
    assert bytes(paper[TOPICS.left_image][0].data) != bytes(ideal[TOPICS.left_image][0].data)
    res = RIG_PAPER["rig_encoder_resolution"]
    q = np.array([m.position for m in paper[TOPICS.frame_joint_states]])
    np.testing.assert_allclose(q / res, np.round(q / res), atol=1e-6)
    frames = {(m.header.stamp.sec, m.header.stamp.nanosec) for m in paper[TOPICS.left_info]}
    answered = {(m.header.stamp.sec, m.header.stamp.nanosec) for m in paper[TOPICS.joint_command]}
    assert len(frames - answered) <= 1
