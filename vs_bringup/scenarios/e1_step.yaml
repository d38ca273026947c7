# E1 (Sec. 4.3): static visual servoing of a still target — the step response.
# Start: the hand at ʷT_E0 (Eq. 15) sees the marker at ᶜψ_M(0) = [-70, 70, 1000 mm, 0.1, -0.2, 0.12];
# goal ᶜᵈψ_M = [0, 10, 900 mm, 0, 0, 0]. Paper: without MFF the hand oscillates from 6 s to 28 s and settles
# after ≈ 30 s; with MFF position ≈ 20 s, orientation ≈ 10 s.
name: e1_step
description: E1 step response, still target, constant goal
paper: {section: "4.3 E1", settling_s: {no_mff: 30, mff_position: 20, mff_orientation: 10}}
duration: 20.0
clock_mode: lockstep
seed: 1
mff: hand
# the stated start pose ᶜψ_M(0), once: vs-run gives it to the sim (the still marker is placed so that the start
# hand pose sees it there: c_psi_m_at_start) and to the recogniser (start_c_psi_m: its GA's first population with
# initial_population start, vs-run --preset paper; the other presets' GA starts over the whole search box)
start_c_psi_m: [-0.070, 0.070, 1.000, 0.1, -0.2, 0.12]
goal: {mode: constant, c_psi_m: [0.0, 0.010, 0.900, 0.0, 0.0, 0.0]}
record: {images: all}
nodes:
  sim:
    executable: vs-sim
    params:
      marker_source: param
      # ʷT_E0 (Eq. 15) moved 0.25 m towards the base along x_W: from the printed ʷT_E0 the goal camera pose
      # is out of the PA-10's reach. The shift changes the posture (elbow 112.6 deg instead of 70.3 deg) and
      # keeps the Jacobian's condition number near 10 all the way to the goal: docs/DEVIATIONS.md (generated
      # by scripts/deviations.py). The relative poses (start, goal) are the paper's; the analysis in Σ_E0 is
      # unaffected.
      q_start: [0.0, 0.269746, 0.0, 1.964831, 0.0, -0.66378, -1.570796]
  recognition:
    executable: vs-recognition
    params:
      markers: true  # /recognition/markers for Foxglove / RViz (model, GA population, MFF prediction)
  servo:
    executable: vs-servo
    params:
      goal_mode: constant
      goal_c_psi_m: [0.0, 0.010, 0.900, 0.0, 0.0, 0.0]
