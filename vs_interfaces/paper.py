"""The paper's numbers (Song & Minami, Sec. 4), written once: the experiments' start and goal poses, the values
of Eq. 19-24, the figures the paper reports (E1 settling, Table 3), and the suite's documented deviations from
them. Parameters (node ``SPECS`` defaults), scenarios (checked by tests/unit/test_paper_constants.py), tests and
the reproduction (``vs-run reproduce``) take them from here. No rclpy, no numpy: plain tuples.

Poses are ψ = [x, y, z, ε1, ε2, ε3] (m, quaternion vector part). ʷT_E0 (Eq. 15) and ᴿT_M (Eq. 20) are frames of
the contract: ``vs_interfaces.contract.W_T_E0`` and ``R_T_M``.
"""

from __future__ import annotations

# --- E1 (Sec. 4.3): step response, still target, constant goal -------------------------------------------------
#: ᶜψ_M(0): the marker as the hand's camera sees it at the start.
E1_START_C_PSI_M: tuple[float, ...] = (-0.07, 0.07, 1.0, 0.1, -0.2, 0.12)
#: ᶜᵈψ_M: the goal, the marker 0.9 m ahead of the camera, 10 mm below its axis (also E3's goal).
E1_GOAL_C_PSI_M: tuple[float, ...] = (0.0, 0.010, 0.900, 0.0, 0.0, 0.0)
#: Settling times the paper reports for E1 [s].
E1_SETTLING_S = {"no_mff": 30.0, "mff_position": 20.0, "mff_orientation": 10.0}
E1_PAPER_TEXT = "without MFF ≈ 30 s (oscillating 6–28 s); with MFF position ≈ 20 s, orientation ≈ 10 s"

# --- E2 (Sec. 4.3): time-varying goal, Eq. (19) ----------------------------------------------------------------
#: Eq. (19): ᶜᵈx_M(t) = A sin(2πt/T), ᶜᵈy_M, ᶜᵈz_M constant, ᶜᵈε = 0 [m].
E2_SINUSOID_AMPLITUDE = 0.100
E2_SINUSOID_Y = 0.070
E2_SINUSOID_Z = 1.300
#: The three periods T of Table 3 [s].
E2_PERIODS_S: tuple[float, ...] = (60.0, 40.0, 20.0)
#: ᶜψ_M(0) of E2: the goal's pose at t = 0.
E2_START_C_PSI_M: tuple[float, ...] = (0.0, E2_SINUSOID_Y, E2_SINUSOID_Z, 0.0, 0.0, 0.0)

# --- E3 (Sec. 4.3): moving target, Eq. (20)-(24) ---------------------------------------------------------------
#: Eq. (21): θ_d = a sin(2πt/T), a [deg], T [s].
E3_TURN_AMPLITUDE_DEG = 8.0
E3_TURN_PERIOD_S = 40.0
#: Eq. (24) prints ʷT_R(0) with x = −1938 mm; the marker must be in front of the camera (+x_W): +1.938 m.
E3_INITIAL_X_PRINTED = -1.938
E3_INITIAL_X = 1.938

#: F̄ (Eq. 14) the paper reports with the hand still (Sec. 4.3: the reference MFF's F̄ is compared with).
STILL_FBAR = 0.9126

#: Table 3 of the paper, E2: (T [s], MFF) -> (F̄; RMS x, y, z in mm; RMS ε1, ε2, ε3).
TABLE3: dict[tuple[int, bool], tuple[float, ...]] = {
    (60, False): (0.8416, 73.92, 92.06, 37.25, 0.035, 0.029, 0.025),
    (60, True): (0.9032, 51.00, 52.85, 21.46, 0.020, 0.020, 0.014),
    (40, False): (0.7822, 80.39, 82.94, 37.92, 0.032, 0.041, 0.034),
    (40, True): (0.9052, 43.78, 51.48, 18.16, 0.019, 0.018, 0.014),
    (20, False): (0.7241, 96.39, 76.48, 31.63, 0.022, 0.045, 0.043),
    (20, True): (0.9068, 51.04, 56.46, 21.43, 0.022, 0.019, 0.015),
}

# --- the suite's documented deviations (README, "deviations") --------------------------------------------------
#: E1 starts the hand at ʷT_E0 moved 0.25 m towards the base along x_W [m]: from ʷT_E0 itself the goal camera
#: pose is out of the PA-10's reach. The relative poses are the paper's; the posture and the condition number
#: of every shift are in docs/DEVIATIONS.md (scripts/deviations.py).
E1_HAND_START_SHIFT: tuple[float, ...] = (-0.25, 0.0, 0.0)
#: E3 places the robot at x = 1.518 m = 918 + 900 - 300 mm (ʷT_E0's x + the goal's depth - ᴿT_M's offset): the
#: converged hand pose is then the paper's ʷT_E0 (at E3_INITIAL_X the goal is out of reach; docs/DEVIATIONS.md).
E3_INITIAL_X_REACHABLE = 1.518
