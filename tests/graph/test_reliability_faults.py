"""Faults (issues #9, #17): SIGKILL / SIGSTOP of each node during E1.

* ``test_arm_stops_when_*``: the E1 graph (vs-sim lockstep, vs-recognition, vs-servo) through the harness;
  the servo or the recogniser is killed while the arm moves; the sim keeps stepping (each frame after its
  ``lockstep_timeout``, q̇_d = 0): the speed is below 10 % within 0.2 s and every joint below 0.01 rad/s
  within 0.3 s of sim time after the stamp of the last command the servo sent (measured on /joint_states).
* ``test_vs_run_kill_each_node``: through ``vs-run --fault-hold`` with the recorder: each node killed in turn
  -> vs-run notices within 1 s wall (its "node ... died" line), exits 1 naming the node, keeps the survivors
  running a few seconds; the MCAP is readable, starts with the first command and shows the arm after the
  fault (at rest within 0.3 s / frozen with the sim / undisturbed by the recorder's death).
* respawn: recognition with ``respawn: true`` is killed at 2 s; the respawned node re-acquires the target
  within a bound, the servo passes through HOLDING_LOST_TARGET back to TRACKING, the hand re-converges and
  the run completes (exit 0).
* hangs: SIGSTOP of the servo / the sim -> vs-run's hang detection names it.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import psutil
import pytest
import yaml
from sensor_msgs.msg import JointState

from vs_bringup import pdeathsig
from vs_bringup import scenario as sc
from vs_interfaces.contract import TOPICS, qos
from vs_interfaces.conversions import stamp_to_ns
from vs_testing import read_mcap_messages
from vs_testing.results import record_case

pytestmark = [pytest.mark.graph, pytest.mark.slow]

S = 1_000_000_000
VS_RUN = str(Path(sys.executable).parent / "vs-run")
REST = 0.01  # rad/s: every joint slower than this = at rest
STOP_WITHIN_S = 0.2  # sim s: the speed is below 10 % of what it was at the fault
REST_WITHIN_S = 0.3  # sim s: every joint below REST (issue #17; measured 0.275-0.283 s)


def time_to_rest(stamps_ns: np.ndarray, qd: np.ndarray, t_fault_ns: int, rest: float = REST) -> float | None:
    """Sim seconds from ``t_fault_ns`` until every later sample has all |q̇| < ``rest`` (None: never)."""
    order = np.argsort(stamps_ns)
    stamps_ns, qd = stamps_ns[order], qd[order]
    moving = np.abs(qd).max(axis=1) >= rest
    after = stamps_ns >= t_fault_ns
    if not after.any():
        return None
    idx = np.nonzero(after & moving)[0]
    if idx.size == 0:
        return 0.0
    last_moving = idx[-1]
    if last_moving + 1 >= len(stamps_ns):
        return None  # still moving at the end of the record
    # to the ns the stamps have: 300000000 ns is 0.3 s, not 0.30000000000000004 (the bound is inclusive)
    return round((stamps_ns[last_moving + 1] - t_fault_ns) * 1e-9, 9)


# ------------------------------------------------------------------------------------------------------
# the sim's watchdog through the harness
# ------------------------------------------------------------------------------------------------------
def _e1_params():
    s = sc.load("e1_step")
    s["record"]["enabled"] = False
    p = {n: sc.node_params(s, n) for n in s["nodes"]}
    p["sim"]["lockstep_timeout"] = 0.3  # wall s: the sim steps on quickly once nobody answers
    return s, p


@pytest.mark.parametrize("victim", ["servo", "recognition"])
def test_arm_stops_when_a_node_is_killed(ros_graph, victim):
    g = ros_graph
    s, params = _e1_params()
    states: list[tuple[int, list]] = []
    cmds: list[int] = []
    g.node.create_subscription(
        JointState,
        TOPICS.joint_states,
        lambda m: states.append((stamp_to_ns(m.header.stamp), list(m.velocity))),
        qos("state"),
    )
    g.node.create_subscription(
        JointState, TOPICS.joint_command, lambda m: cmds.append(stamp_to_ns(m.header.stamp)), qos("command")
    )
    for name in sc.start_order(s):
        g.start_node(s["nodes"][name]["executable"], params=params[name], name=name)
    # the kill lands while the arm moves: after 1.5 s of E1 and once the servo drives it (when the GA acquires
    # the marker depends on its seed)
    g.spin_until(
        lambda: states and states[-1][0] > 1.5 * S and np.abs(states[-1][1]).max() > 10 * REST,
        240,
        what="the arm moving after 1.5 s of E1 (sim time)",
    )
    qd_now = np.abs(states[-1][1]).max()
    os.killpg(g.nodes[victim].proc.pid, signal.SIGKILL)
    g.nodes[victim].proc.wait(timeout=30)
    del g.nodes[victim]  # expected dead: the harness must not fail on it
    g.spin_for(1.0, check_nodes=False)
    t_fault = max(cmds)  # the last command the sim could act on answers this frame
    g.spin_until(lambda: states[-1][0] > t_fault + 0.6 * S, 120, what="0.6 s of sim time after the fault")
    stamps = np.array([t for t, _ in states])
    qd = np.array([v for _, v in states])
    near = np.abs(stamps - t_fault) < 0.05 * S
    moving_at_fault = np.abs(qd[near]).max()
    dt = time_to_rest(stamps, qd, t_fault)
    dt10 = time_to_rest(stamps, qd, t_fault, 0.1 * moving_at_fault)
    prof = [
        (round((t - t_fault) * 1e-9, 3), round(float(np.abs(v).max()), 3))
        for t, v in zip(stamps, qd)
        if 0 <= t - t_fault <= 0.4 * S
    ][::6]
    print(f"profile (s after fault, max|q̇|): {prof}")
    print(f"below 10 % of the speed at the fault after {dt10} s; ", end="")
    print(
        f"kill {victim}: |q̇|max at the fault {moving_at_fault:.3f} rad/s (at the kill {qd_now:.3f}); "
        f"arm at rest {dt} s (sim) after the last command's stamp {t_fault * 1e-9:.3f} s"
    )
    assert moving_at_fault > 3 * REST, "the arm was not moving at the fault: nothing measured"
    # the watchdog's q̇_d = 0 acts within 0.2 s (speed below 10 %); the amplifier's tail to < 0.01 rad/s
    # takes longer (measured 0.275 s), bounded here at 0.3 s
    assert dt10 is not None and dt10 <= STOP_WITHIN_S, f"speed below 10 % only after {dt10} s"
    assert dt is not None and dt <= REST_WITHIN_S, f"arm at rest only after {dt} s"
    assert g.nodes["sim"].alive()
    record_case(
        "faults",
        f"arm_stops[{victim}]",
        {"q_dot_at_fault": float(moving_at_fault), "below_10pct_s": dt10, "at_rest_s": dt, "t_fault_s": t_fault * 1e-9},
    )


# ------------------------------------------------------------------------------------------------------
# through vs-run
# ------------------------------------------------------------------------------------------------------


class VsRun:
    """vs-run as a subprocess whose output lines are time-stamped (wall) as they arrive."""

    def __init__(self, args, out: Path):
        self.out = out
        self.proc = subprocess.Popen(
            pdeathsig.wrap([VS_RUN, *args, "--out", str(out)]),  # a killed pytest takes vs-run (and its nodes) along
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            text=True,
            start_new_session=True,
            bufsize=1,
        )
        self.lines: list[tuple[float, str]] = []
        self._t = threading.Thread(target=self._read, daemon=True)
        self._t.start()

    def _read(self):
        for line in self.proc.stdout:
            self.lines.append((time.monotonic(), line.rstrip()))

    def first(self, text: str) -> float | None:
        return next((t for t, l in self.lines if text in l), None)

    def text(self) -> str:
        return "\n".join(l for _, l in self.lines)

    def child(self, exe: str):
        for k in psutil.Process(self.proc.pid).children(recursive=True):
            try:
                if exe in " ".join(k.cmdline()):
                    return k
            except psutil.Error:
                continue
        return None

    def wait_sim_time(self, t: float, timeout=240):
        """Until vs-run's progress line shows sim time >= t (it prints every 5 s off a tty) or the MCAP grew."""
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if self.proc.poll() is not None:
                raise AssertionError(f"vs-run ended early:\n{self.text()[-3000:]}")
            for _, l in reversed(self.lines):
                if l.startswith("[vs-run] t="):
                    if float(l.split("t=")[1].split("/")[0]) >= t:
                        return
                    break
            time.sleep(0.2)
        raise AssertionError(f"sim time {t} s not reached:\n{self.text()[-3000:]}")

    def wait(self, timeout=180) -> int:
        rc = self.proc.wait(timeout=timeout)
        self._t.join(timeout=10)
        return rc


EXE = {"sim": "vs-sim", "recognition": "vs-recognition", "servo": "vs-servo", "recorder": "vs-record"}
KILL_AT_S = 1.5  # sim s: the arm moves fast then (E1's step response)
FAULT_HOLD_S = 8.0  # wall s vs-run keeps the survivors after the fault: >= 0.6 s of sim time at 0.3 s per frame
RESPAWN_KILL_AT_S = 2.0
# sim s from the new recogniser's first estimate to TRACKING (the spread over a loop of this test:
# benchmarks/results/respawn_loop.json); a fresh suite GA can stall in a local optimum, rarely since a stalled start
# begins afresh (restart_patience; benchmarks/results/bench_fresh_ga_restart.json): room for one stall and restart
REACQUIRE_WITHIN_S = 12.0
RESPAWN_RUN_S = 20.0  # the run's duration: a stalled fresh GA still re-converges before the end
RECONVERGED_MM = 5.0  # |e_p| at the end of the run
LOCKSTEP_TIMEOUT_S = 0.3  # wall s the sim waits for an answer before stepping on with q̇_d = 0
FRAME_RATE = 30.0  # frames per sim second (E1)
MAX_GAP_S = 2.0  # sim s from the old node's last estimate until every frame is answered (measured 0.3-0.5 s)


def metadata(mcap: Path, name: str) -> dict:
    from mcap.reader import make_reader

    with open(mcap, "rb") as f:
        return next((dict(m.metadata) for m in make_reader(f).iter_metadata() if m.name == name), {})


def publish_time_s(mcap: Path, topic: str, stamp) -> float:
    """Wall time [s] the publisher sent the message of ``topic`` stamped ``stamp`` (its MCAP publish_time)."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    with open(mcap, "rb") as f:
        for _s, _c, m, ros in make_reader(f, decoder_factories=[DecoderFactory()]).iter_decoded_messages(
            topics=[topic]
        ):
            if ros.header.stamp.sec == stamp.sec and ros.header.stamp.nanosec == stamp.nanosec:
                return m.publish_time * 1e-9
    raise AssertionError(f"no {topic} message stamped {stamp}")


def missed_commands(sim_log: str) -> int:
    """The sim's own count of frames no command answered (its last summary line)."""
    import re

    counts = re.findall(r"missed commands (\d+)", sim_log)
    assert counts, "the sim logged no summary"
    return int(counts[-1])


@pytest.mark.long
@pytest.mark.parametrize("victim", ["recognition", "servo", "sim", "recorder"])
def test_vs_run_kill_each_node(tmp_path, victim):
    """Each node killed at 1.5 s of E1 through vs-run with ``--fault-hold``: vs-run notices within 1 s and
    names the node; the survivors keep running FAULT_HOLD_S so that the recording shows the arm after the fault.

    What "at rest" means per victim: servo or recognition (in the control loop) -> the sim's watchdog applies
    q̇_d = 0 and every joint is below REST within REST_WITHIN_S of the last command, measured on the recorded
    /joint_states; sim (the arm itself) -> its state is frozen with it: no joint state, clock or frame is
    published after the kill, and nothing answers a frame any more; recorder (not in the loop) -> control goes
    on undisturbed until vs-run stops the graph: the sim counts no missed command."""
    out = tmp_path / victim
    run = VsRun(
        [
            "e1_step",
            "--set",
            "duration=60",
            "--set",
            "nodes.sim.params.lockstep_timeout=0.3",
            "--progress-interval",
            "0.2",
            "--fault-hold",
            str(FAULT_HOLD_S),
        ],
        out,
    )
    run.wait_sim_time(KILL_AT_S)
    proc = run.child(EXE[victim])
    assert proc is not None
    proc.send_signal(signal.SIGKILL)
    t_kill = time.monotonic()
    rc = run.wait(timeout=240)
    text = run.text()
    t_notice = run.first(f"node {victim!r} died")
    assert rc == 1, text[-3000:]
    assert t_notice is not None, text[-3000:]
    notice = t_notice - t_kill
    assert f"FAILED: node {victim!r} died" in text and f"{victim}.log" in text
    assert notice < 1.0, f"vs-run noticed after {notice:.2f} s"
    msgs = read_mcap_messages(out / "run.mcap", tolerant=victim == "recorder")
    kept = sum(len(v) for v in msgs.values())
    js = msgs[TOPICS.joint_states]
    stamps = np.array([stamp_to_ns(m.header.stamp) for m in js])
    qd = np.array([list(m.velocity) for m in js])
    cmd_stamps = [stamp_to_ns(m.header.stamp) for m in msgs[TOPICS.joint_command]]
    t_fault = max(cmd_stamps)
    recorded_after = (stamps.max() - t_fault) * 1e-9
    assert len(msgs[TOPICS.pose_estimate]) > 30 and kept > 500, kept
    assert min(cmd_stamps) == 0, "the recording lacks the first command (the recorder matched the servo late)"
    sim_log = (out / "logs" / "sim.log").read_text()
    summary = (
        f"kill {victim}: vs-run noticed after {notice:.3f} s wall, exit {rc}; MCAP {kept} messages "
        f"({len(js)} joint states to {stamps.max() * 1e-9:.3f} s); recorded {recorded_after:.3f} s after the "
        f"last command ({t_fault * 1e-9:.3f} s)"
    )
    if victim in ("servo", "recognition"):
        near = np.abs(stamps - t_fault) < 0.05 * S
        moving = float(np.abs(qd[near]).max())
        rest = time_to_rest(stamps, qd, t_fault)
        print(f"{summary}; |q̇|max at the fault {moving:.3f} rad/s; arm at rest after {rest} s")
        assert moving > 3 * REST, "the arm was not moving at the fault: nothing measured"
        assert recorded_after >= REST_WITHIN_S + 0.1, f"only {recorded_after:.3f} s recorded after the fault"
        assert rest is not None and rest <= REST_WITHIN_S, f"arm at rest only after {rest} s"
    elif victim == "sim":
        gone = time.monotonic()
        t_clock = max(stamp_to_ns(m.clock) for m in msgs[TOPICS.clock])
        frames = [stamp_to_ns(m.header.stamp) for m in msgs[TOPICS.frame_joint_states]]
        print(f"{summary}; last /clock {t_clock * 1e-9:.3f} s, last frame {max(frames) * 1e-9:.3f} s")
        # frozen: nothing after the last frame but the physics up to the next one, and no command for a
        # frame that was never published
        assert stamps.max() <= max(frames) + 34_000_000 and t_clock <= max(frames) + 34_000_000
        assert t_fault <= max(frames)
        assert gone - t_kill >= FAULT_HOLD_S - 1.0  # the survivors were kept: the freeze is not the stop
    else:  # recorder
        missed = missed_commands(sim_log)
        print(f"{summary}; the sim missed {missed} commands")
        assert missed == 0, f"killing the recorder disturbed the control loop: {missed} frames unanswered"
    record_case(
        "faults",
        f"kill[{victim}]",
        {
            "noticed_s": notice,
            "exit_code": rc,
            "mcap_messages": kept,
            "recorded_to_s": float(stamps.max() * 1e-9),
            "recorded_after_fault_s": float(recorded_after),
            "at_rest_s": time_to_rest(stamps, qd, t_fault) if victim in ("servo", "recognition") else None,
        },
    )


def respawn_window(frame_stamps: list[int], cmd_stamps: list[int], est_stamps: list[int], t_old: int) -> dict:
    """The frames of a respawn, around the killed recogniser's last estimate ``t_old``.

    ``window``: from the first frame after the last command before ``t_old`` (the old node's last estimate may
    have reached the recorder and not the servo: the kill cut its delivery) up to ``steady``, the first frame from
    which on every frame has a recorded estimate and a command. In the window, ``no_command`` frames nobody
    answered in time (the sim stepped each after its lockstep_timeout with q̇_d = 0: the outage, and a cold new
    node's first slow answers) and ``unrecorded`` ones the servo answered but whose estimate the recording lacks
    (published before the recorder matched the new publisher). ``outside``: any frame before the window without
    an estimate or a command (lost elsewhere: must be none)."""
    cmds, ests = set(cmd_stamps), set(est_stamps)
    frames = sorted(set(frame_stamps))
    last_cmd = max((t for t in cmds if t <= t_old), default=-1)
    complete = [t in cmds and t in ests for t in frames]
    steady_i = len(frames)
    while steady_i > 0 and complete[steady_i - 1] and frames[steady_i - 1] > last_cmd:
        steady_i -= 1
    steady = frames[steady_i] if steady_i < len(frames) else None
    window = [t for t in frames[:steady_i] if t > last_cmd]
    return {
        "window": window,
        "steady": steady,
        "no_command": [t for t in window if t not in cmds],
        "unrecorded": [t for t in window if t in cmds and t not in ests],
        "outside": [t for t, ok in zip(frames, complete) if t <= last_cmd and not ok],
    }


def test_vs_run_respawned_recognition_reacquires_and_the_run_completes(tmp_path):
    """vs-recognition (``respawn: true``) is SIGKILLed at 2 s of a 20 s E1. The new recogniser's GA starts from
    a fresh population (its generation count starts again): it may need some generations (measured 0-38) to
    become valid -- the servo holds (HOLDING_LOST_TARGET) meanwhile -- or be valid at once (a fresh population
    seeded near the marker: observed in 2 of 3 CI runs, the cause of the test's earlier failures, issue #17).
    Either way the servo tracks again within REACQUIRE_WITHIN_S, the hand re-converges and the run completes.

    The hold: vs-run removes its ``vs_run_recorder_matched`` node when the recogniser dies and shows it again
    once the recorder has matched the new recogniser's publishers; the lockstep sim (``lockstep_hold_for_nodes``)
    holds meanwhile and re-publishes the awaited frame at the release. So the recording holds the new node's
    estimates from its first one (before the hold, 0-21 of them were lost: the recorder matched the new
    publisher after the servo did; once, under CI load, so many that the generation count's restart was not
    recorded at all), and the recorder lost nothing on any topic.

    Losses at the respawn: the frames between the old node's last estimate and the start of the hold (and one
    after the release if the servo matched the new publisher late) had neither estimate nor command (the sim
    stepped each after lockstep_timeout with q̇_d = 0): their number is bounded by the respawn's wall time /
    lockstep_timeout, and no frame outside that gap lacks an estimate or a command.

    The kill is placed by sim time (vs-run's progress every 0.2 s wall). Before, the progress came every 5 s
    wall and the kill landed anywhere from 2 s to the last second of the run depending on the machine's speed;
    a kill after ~6.8 s left the fresh GA too few frames: "HOLDING_LOST_TARGET to the end" (issue #17)."""
    s = yaml.safe_load(sc.resolve_path("e1_step").read_text())
    s["nodes"]["recognition"].update(respawn=True, respawn_delay=0.5, max_respawns=2)
    s["nodes"]["sim"]["params"]["lockstep_timeout"] = LOCKSTEP_TIMEOUT_S
    s["duration"] = RESPAWN_RUN_S
    path = tmp_path / "e1_respawn.yaml"
    path.write_text(yaml.safe_dump(s))
    out = tmp_path / "respawn"
    run = VsRun([str(path), "--progress-interval", "0.2"], out)
    run.wait_sim_time(RESPAWN_KILL_AT_S)
    proc = run.child("vs-recognition")
    assert proc is not None
    old_pid = proc.pid
    proc.send_signal(signal.SIGKILL)
    t_kill, t_kill_wall = time.monotonic(), time.time()
    new_pid = None
    while new_pid in (None, old_pid) and run.proc.poll() is None and time.monotonic() - t_kill < 120:
        k = run.child("vs-recognition")
        new_pid = k.pid if k is not None else None
        time.sleep(0.05)
    rc = run.wait(timeout=400)
    text = run.text()
    assert rc == 0, text[-4000:]
    t_resp = run.first("respawning (1/2)")
    t_ready = run.first("recognition respawned")
    assert t_resp is not None and t_resp - t_kill < 1.0
    assert t_ready is not None, text[-4000:]
    assert new_pid is not None and new_pid != old_pid, "no new vs-recognition process"
    msgs = read_mcap_messages(out / "run.mcap")
    st = msgs[TOPICS.servo_status]
    times = np.array([stamp_to_ns(m.header.stamp) * 1e-9 for m in st])
    est = msgs[TOPICS.pose_estimate]
    gens = [m.generation for m in est]
    # the new node's first estimate: its generation count starts again (a new GA, a new publisher)
    restarts = [i for i in range(1, len(gens)) if gens[i] < gens[i - 1]]
    assert len(restarts) == 1, f"generation count restarted {len(restarts)} times: {restarts} ({gens})"
    sim_log = (out / "logs" / "sim.log").read_text()
    assert sim_log.count("lockstep: holding at") == 1 and sim_log.count("lockstep: released after") == 1, sim_log[
        -3000:
    ]
    assert run.first("recorder matched the respawned recognition's publishers") is not None, text[-4000:]
    restart = restarts[0]
    lost = metadata(out / "run.mcap", "lost")
    t_old = stamp_to_ns(est[restart - 1].header.stamp) * 1e-9  # the killed node's last estimate
    t_restart = stamp_to_ns(est[restart].header.stamp) * 1e-9
    assert RESPAWN_KILL_AT_S - 0.1 <= t_old <= RESPAWN_KILL_AT_S + 1.0, f"the kill landed at {t_old:.3f} s"
    after = times >= t_restart
    seq = [m.state for m, a in zip(st, after) if a]
    first_valid = est[restart].valid
    # an invalid first estimate -> the servo holds; a valid one -> it tracks at once (both seen, issue #17)
    assert seq[0] == (0 if first_valid else 1) or (first_valid and seq[0] == 2), (first_valid, seq[:5])
    i_track = next((i for i, s_ in enumerate(seq) if s_ in (0, 2)), None)
    assert i_track is not None, f"the servo did not resume TRACKING after the respawn: {sorted(set(seq))}"
    t_track = times[after][i_track]
    assert t_track - t_restart <= REACQUIRE_WITHIN_S, f"re-acquired after {t_track - t_restart:.3f} s"
    # a fresh GA may dip below the validity threshold once or twice while it converges (the servo holds on those
    # frames): what must hold is re-convergence -- tracking through the whole last second of the run
    last_second = [m.state for m, t_ in zip(st, times) if t_ >= times[-1] - 1.0]
    assert len(last_second) >= 29 and all(s_ in (0, 2) for s_ in last_second), (
        f"not tracking through the last second: {sorted(set(last_second))}"
    )
    relost = sum(1 for a, b in zip(seq[i_track:], seq[i_track + 1 :]) if a in (0, 2) and b == 1)
    e = st[-1].position_error
    err = 1000 * np.sqrt(e.x**2 + e.y**2 + e.z**2)
    assert times[-1] >= s["duration"] - 0.05 and err < RECONVERGED_MM, f"|e_p| {err:.1f} mm at {times[-1]:.2f} s"
    # losses at the respawn, counted on the recorded frames (the sim's per-frame joint states)
    frame_stamps = [stamp_to_ns(m.header.stamp) for m in msgs[TOPICS.frame_joint_states]]
    gap = respawn_window(
        frame_stamps,
        [stamp_to_ns(m.header.stamp) for m in msgs[TOPICS.joint_command]],
        [stamp_to_ns(m.header.stamp) for m in est],
        stamp_to_ns(est[restart - 1].header.stamp),
    )
    n_gap, n_unrec = len(gap["no_command"]), len(gap["unrecorded"])
    assert not gap["outside"] and gap["steady"] is not None, gap
    # the new GA counts generations from 0, one per frame pair: no more generations before its first recorded
    # estimate than frames since the old node's last one
    t_old_ns, t_restart_ns = (stamp_to_ns(est[i].header.stamp) for i in (restart - 1, restart))
    before_first = sum(1 for t in set(frame_stamps) if t_old_ns < t < t_restart_ns)
    assert gens[restart] <= before_first < gens[restart - 1], (gens[restart - 1 : restart + 2], before_first)
    assert n_unrec == 0, f"the recorder missed the new recogniser's first {n_unrec} estimates (the hold failed)"
    # each unanswered frame cost the sim one lockstep_timeout of wall time: the window holds no more of them than
    # the outage (kill -> the estimate of the first steady frame, wall) explains; the new node answers steadily
    # within MAX_GAP_S of sim time after the old one's last estimate
    steady_est = next(m for m in est if stamp_to_ns(m.header.stamp) == gap["steady"])
    outage = publish_time_s(out / "run.mcap", TOPICS.pose_estimate, steady_est.header.stamp) - t_kill_wall
    assert 0 <= n_gap <= outage / LOCKSTEP_TIMEOUT_S + 1, (n_gap, outage)
    assert (gap["steady"] - t_old_ns) * 1e-9 <= MAX_GAP_S, gap["steady"]
    # the recorder: nothing lost (the sim held until it had matched the new recogniser's publishers)
    others = {t: v for t, v in lost.items() if t not in ("total", "not_counted")}
    assert not others, f"the recorder lost messages: {lost}"
    # and it could count them on the respawned node's topic (two writers matched, one of them dead)
    assert TOPICS.pose_estimate not in json.loads(lost["not_counted"]), lost
    print(
        f"respawn: vs-run respawned after {t_resp - t_kill:.3f} s wall (ready after {t_ready - t_kill:.3f} s); old "
        f"recogniser's last estimate {t_old:.3f} s, new one's first {t_restart:.3f} s sim (generation "
        f"{gens[restart]}, valid {first_valid}); outage {outage:.3f} s wall, {n_gap} frames without a command "
        f"({n_gap / FRAME_RATE:.2f} s sim), {n_unrec} estimates unrecorded, steady from "
        f"{gap['steady'] * 1e-9:.3f} s; TRACKING again at "
        f"{t_track:.3f} s ({t_track - t_restart:.3f} s, {i_track} cycles); final |e_p| {err:.1f} mm at "
        f"{times[-1]:.2f} s; recorder lost {lost}; target lost again {relost} time(s) while the fresh GA converged"
    )
    record_case(
        "faults",
        "respawn[recognition]",
        {
            "respawning_after_s": t_resp - t_kill,
            "old_last_estimate_s": t_old,
            "new_first_recorded_s": t_restart,
            "new_first_generation": int(gens[restart]),
            "new_first_valid": bool(first_valid),
            "frames_without_command": n_gap,
            "estimates_unrecorded": n_unrec,
            "outage_wall_s": outage,
            "tracking_again_after_s": float(t_track - t_restart),
            "final_position_error_mm": float(err),
            "duration_s": s["duration"],
        },
    )


@pytest.mark.long
@pytest.mark.parametrize("victim", ["servo", "sim"])
def test_vs_run_detects_a_hung_node(tmp_path, victim):
    out = tmp_path / f"hang_{victim}"
    run = VsRun(
        ["e1_step", "--set", "duration=60", "--hang-timeout", "5", "--set", "nodes.sim.params.lockstep_timeout=0.3"],
        out,
    )
    run.wait_sim_time(1.5)
    proc = run.child(EXE[victim])
    proc.send_signal(signal.SIGSTOP)
    t_stop = time.monotonic()
    rc = run.wait(timeout=240)
    text = run.text()
    assert rc == 1, text[-3000:]
    assert "hung?" in text and f"{victim!r}" in text.split("FAILED:")[1], text[-3000:]
    t_notice = run.first("hung?")  # the line vs-run prints at once, before stopping the graph
    t_exit = run.first("FAILED:")
    print(
        f"SIGSTOP {victim}: vs-run noticed the hang {t_notice - t_stop:.2f} s wall later (hang timeout 5 s), "
        f"graph stopped and FAILED printed after {t_exit - t_stop:.2f} s"
    )
    # well before the 60 s run would have ended: the timeout plus generous slack for a loaded 2-core machine
    # (the measured figure is printed above and reported in docs/RELIABILITY.md)
    assert t_notice - t_stop < 5.0 + 15.0
    read_mcap_messages(out / "run.mcap")  # readable
    record_case(
        "faults",
        f"hang[{victim}]",
        {"noticed_s": t_notice - t_stop, "failed_printed_s": t_exit - t_stop, "exit_code": rc, "hang_timeout_s": 5.0},
    )
