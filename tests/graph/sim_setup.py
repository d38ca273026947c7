"""A vs-sim for graph tests of the servo loop without recognition (the test publishes the estimates)."""

from __future__ import annotations

from vs_interfaces.contract import FRAME_CAMERA
from vs_interfaces.paper import E1_START_C_PSI_M


def start_blind_lockstep_sim(g, q0):
    """vs-sim in lockstep at ``q0`` with the marker at E1's start; tiny images (nobody looks at them)."""
    return g.start_node(
        "vs-sim",
        name="sim",
        params={
            "clock_mode": "lockstep",
            "q_start": [float(v) for v in q0],
            "c_psi_m_at_start": list(E1_START_C_PSI_M),
            "image_width": 64.0,
            "image_height": 48.0,  # nobody looks at the images here: keep rendering cheap
            "lockstep_timeout": 30.0,  # a loaded machine must not turn into missed commands
        },
    )


def truth_as_estimate(msg):
    """The test's "recogniser": /ground_truth/c_T_m republished as a valid PoseEstimate, fitness 0.9."""
    from vs_interfaces.msg import PoseEstimate

    est = PoseEstimate()
    est.header = msg.header
    est.header.frame_id = FRAME_CAMERA
    est.pose = msg.pose
    est.fitness, est.valid, est.estimator = 0.9, True, "ground_truth"
    return est
