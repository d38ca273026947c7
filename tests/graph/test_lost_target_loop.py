"""The real loop loses its target: vs-sim hides the whole marker for a sim-time interval (hide_interval), with
vs-recognition and vs-servo as real processes in lockstep. Before: the servo tracks and the arm moves; while
hidden: HOLDING_LOST_TARGET on every frame, q̇_d = 0 and the arm comes to rest; after: the GA re-acquires,
the servo tracks again and the hand converges to the goal. Checked on vs-sim's ground truth (issue #13.6)."""

from __future__ import annotations

import numpy as np
import pytest
from geometry_msgs.msg import PoseStamped
from sensor_msgs.msg import JointState

from vs_interfaces import se3
from vs_interfaces.contract import TOPICS, qos
from vs_interfaces.conversions import joint_state_to_arrays, pose_to_se3, stamp_to_ns
from vs_servo import params as P
from vs_servo.control import StatusCode

pytestmark = pytest.mark.graph

S = 1_000_000_000
START_C_PSI_M = [0.04, 0.05, 0.98, 0.05, -0.05, 0.0]  # ~90 mm and 4 deg from the E1 goal
HIDE = (2.5, 4.0)  # s of sim time
RUN_S = 11.0


def test_servo_holds_while_the_marker_is_hidden_and_converges_after_it_returns(ros_graph):
    from vs_interfaces.msg import PoseEstimate, ServoStatus

    g = ros_graph
    status: dict[int, ServoStatus] = {}
    estimates: dict[int, PoseEstimate] = {}
    error: dict[int, np.ndarray] = {}  # stamp -> true ψ of ᶜT_{C,Cd} (Eq. 6)
    qd: dict[int, np.ndarray] = {}  # frame stamp -> measured joint velocities
    cd_T_m_inv = se3.psi_to_se3(P.E1_GOAL_C_PSI_M).inverse()
    n = g.node
    status_sub = n.create_subscription(
        ServoStatus, TOPICS.servo_status, lambda m: status.__setitem__(stamp_to_ns(m.header.stamp), m), qos("state")
    )
    estimate_sub = n.create_subscription(
        PoseEstimate,
        TOPICS.pose_estimate,
        lambda m: estimates.__setitem__(stamp_to_ns(m.header.stamp), m),
        qos("state"),
    )
    n.create_subscription(
        PoseStamped,
        TOPICS.gt_c_T_m,
        lambda m: error.__setitem__(stamp_to_ns(m.header.stamp), se3.se3_to_psi(pose_to_se3(m.pose) * cd_T_m_inv)),
        qos("state"),
    )
    n.create_subscription(
        JointState,
        TOPICS.frame_joint_states,
        lambda m: qd.__setitem__(
            stamp_to_ns(m.header.stamp), joint_state_to_arrays(m, fields=("velocity",))["velocity"]
        ),
        qos("state"),  # deep: a test process lagging a few frames on a loaded machine loses none
    )
    g.start_node("vs-recognition", name="rec")
    g.start_node("vs-servo", name="servo")
    # the sim's start gate waits for the subscribers of the sim's own topics; the estimate and the status come
    # from the other two nodes, so this test waits until its own subscriptions have matched them (else it can miss
    # the first frames on a loaded machine)
    g.spin_until(
        lambda: estimate_sub.get_publisher_count() >= 1 and status_sub.get_publisher_count() >= 1,
        timeout=120,
        what="the test's subscriptions matched with vs-recognition's and vs-servo's publishers",
    )
    sim = g.start_node(
        "vs-sim",
        name="sim",
        params={
            "c_psi_m_at_start": START_C_PSI_M,
            "hide_interval": list(HIDE),
            "hide_target": "marker",
            "lockstep_timeout": 30.0,  # a loaded machine must not turn into missed commands
            # the sim's start gate can only wait for subscribers it has discovered: name this test's node so the
            # gate waits until it is in the sim's graph (else the test may miss the first frames of the sim's topics)
            "startup_wait_for_nodes": [n.get_name()],
        },
    )
    g.spin_until(lambda: any(t >= RUN_S * S for t in status), timeout=900, what=f"{RUN_S} s of sim time")
    g.spin_for(0.5)

    answered = sorted(t for t in status if t <= RUN_S * S)
    assert len(answered) >= int(RUN_S * 30) - 1  # the servo answered every frame
    # frames whose ground truth, joint state and estimate all arrived (all reliable with deep queues: a shortfall
    # names the topic). A fresh-clone run under a CPU hog missed 17 of 331 (issue #17); rerun under a hog, the
    # missing ones were frame joint states, then published with the images' depth-4 history
    stamps = np.array([s for s in answered if s in error and s in qd and s in estimates])
    missing = {
        name: sum(s not in d for s in answered)
        for name, d in (("ground truth", error), ("frame joint states", qd), ("estimate", estimates))
    }
    assert len(stamps) >= 0.97 * len(answered), f"of {len(answered)} answered frames the test missed {missing}"
    t = stamps * 1e-9
    state = np.array([status[s].state for s in stamps])
    cmd = np.array([np.abs(status[s].q_dot_d).max() for s in stamps])
    speed = np.array([np.abs(qd[s]).max() for s in stamps])
    valid = np.array([estimates[s].valid for s in stamps])
    pos_err = np.array([np.linalg.norm(error[s][:3]) for s in stamps])
    ang_err = np.array([np.linalg.norm(error[s][3:]) for s in stamps])
    assert "missed_command" not in sim.log_path.read_text()

    # 1. before: the GA finds the marker, the servo tracks it and the arm moves towards the goal
    before = t < HIDE[0]
    assert np.any(before & (state == StatusCode.TRACKING) & valid)
    tracking_before = np.flatnonzero(before & (state == StatusCode.TRACKING))
    assert cmd[tracking_before].max() > 0.01 and speed[tracking_before].max() > 0.01
    assert pos_err[before][-1] < pos_err[0] - 0.01  # it has made progress

    # 2. hidden: from the first hidden frame on, every estimate invalid, every status HOLDING_LOST_TARGET
    # with q̇_d = 0; the amplifier brings the arm to rest within 0.3 s and it stays there
    hidden = (t >= HIDE[0]) & (t < HIDE[1])
    assert hidden.sum() >= 40
    assert not valid[hidden].any()
    assert np.all(state[hidden] == StatusCode.HOLDING_LOST_TARGET), set(state[hidden].tolist())
    assert np.all(cmd[hidden] == 0.0)
    at_rest = (t >= HIDE[0] + 0.3) & (t < HIDE[1])
    assert speed[at_rest].max() < 2e-3, speed[at_rest].max()
    held = np.flatnonzero(at_rest)
    assert abs(pos_err[held[-1]] - pos_err[held[0]]) < 1e-3  # the hand did not drift while holding

    # 3. after: re-acquired (valid, TRACKING) within 3 s; the servo's own (estimated) error converges to zero and
    # the true error to the recogniser's still-camera accuracy
    after = t >= HIDE[1]
    back = np.flatnonzero(after & valid & (state == StatusCode.TRACKING))
    assert back.size and t[back[0]] < HIDE[1] + 3.0, t[back[0]] if back.size else None
    est_err = np.array(
        [
            np.linalg.norm([status[s].position_error.x, status[s].position_error.y, status[s].position_error.z])
            for s in stamps
        ]
    )
    tail = t >= RUN_S - 1.0
    print(
        f"\nlost target: tracking before {HIDE[0]} s (|dr| {pos_err[0] * 1e3:.1f} -> "
        f"{pos_err[before][-1] * 1e3:.1f} mm), held {hidden.sum()} frames (max |q_dot| after 0.3 s "
        f"{speed[at_rest].max():.2e} rad/s, frames missed by the test {missing}), "
        f"re-acquired {t[back[0]] - HIDE[1]:.2f} s after reappearing "
        f"(|dr| {pos_err[back[0]] * 1e3:.1f} mm), final |dr| {pos_err[-1] * 1e3:.2f} mm (servo's estimate "
        f"{est_err[-1] * 1e3:.2f} mm), |deps| {ang_err[-1]:.4f}"
    )
    assert np.all(valid[tail]) and np.all(state[tail] == StatusCode.TRACKING)
    # the servo's error is the GA's estimate: it scatters frame to frame by a few mm around its settled value
    assert np.median(est_err[tail]) < 0.002 and est_err[tail].max() < 0.008, est_err[tail]
    assert pos_err[tail].max() < 0.010 and ang_err[tail].max() < 0.01, (pos_err[tail].max(), ang_err[tail].max())
    assert pos_err[-1] < 0.3 * pos_err[back[0]]  # it did converge after the return, not only before the loss
