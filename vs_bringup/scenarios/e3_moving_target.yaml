# E3 (Sec. 4.3): static visual servoing of a moving target. The marker rides a two-wheeled robot
# (ᴿT_M, Eq. 20) placed at ʷT_R(0) = [R_z(0) | (+1518 mm, 0, 0)] (Eq. 24 prints -1938 mm: sign corrected, and
# moved within the arm's reach, see below). The robot stands still for start_delay while the hand converges
# to ᶜᵈψ_M = [0, 10, 900 mm, 0, 0, 0], then turns about its own z: θ_d = 8° sin(2πt/40 s) (Eq. 21), two periods.
name: e3_moving_target
description: E3 moving target, robot turning per Eq. 21
paper: {section: "4.3 E3"}
duration: 100.0
clock_mode: lockstep
seed: 1
mff: hand
# the start pose ᶜψ_M(0): what the hand at ʷT_E0 (Eq. 15) sees of the robot at the paper's x (Eq. 24, sign
# corrected), 420 mm farther than the goal; q_start below keeps it with the robot at the reachable x
# (vs_analysis.kinematic_loop.e3_start, docs/DEVIATIONS.md; tests/unit/test_paper_constants.py checks both)
start_c_psi_m: [0.0, 0.0, 1.32, 0.0, 0.0, 0.0]
goal: {mode: constant, c_psi_m: [0.0, 0.010, 0.900, 0.0, 0.0, 0.0]}
record: {images: all}
nodes:
  mobile:
    executable: vs-mobile-target
    params:
      profile: turn
      start_delay: 20.0  # the hand converges first (Sec. 4.3)
      turn_amplitude_deg: 8.0
      turn_period: 40.0
      # Eq. 24 prints -1938 mm (the marker would be behind the camera); +1938 mm is beyond the PA-10's reach.
      # 1518 mm = 918 + 900 - 300 mm: the converged hand pose is the paper's ʷT_E0 (up to the goal's 10 mm
      # below the optical axis) (docs/DEVIATIONS.md, scripts/deviations.py).
      initial_x: 1.518
  sim:
    executable: vs-sim
    params:
      marker_source: topic
      # the hand 420 mm behind ʷT_E0 along x_W: it sees the robot at the reachable x in the paper's start pose
      q_start: [0.000000, -0.084875, 0.000000, 2.358823, 0.000000, -0.703152, -1.570796]
  recognition:
    executable: vs-recognition
    params: {markers: true}  # /recognition/markers for Foxglove / RViz (model, GA population, MFF prediction)
  servo:
    executable: vs-servo
    params:
      goal_mode: constant
      goal_c_psi_m: [0.0, 0.010, 0.900, 0.0, 0.0, 0.0]
