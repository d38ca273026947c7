# E2 (Sec. 4.3): dynamic visual servoing of a still target — the time-varying goal of Eq. (19):
# ᶜᵈx_M(t) = 100 sin(2πt/T) mm, ᶜᵈy_M = 70 mm, ᶜᵈz_M = 1300 mm, ᶜᵈε = 0, with T = 60, 40, 20 s
# (set nodes.servo.params.sinusoid_period); start ᶜψ_M(0) = [0, 70, 1300 mm, 0, 0, 0]. Paper: Table 3.
name: e2_dynamic
description: E2 time-varying goal (Eq. 19), still target
paper: {section: "4.3 E2", table: 3}
duration: 60.0
clock_mode: lockstep
seed: 1
mff: hand
# the stated start pose ᶜψ_M(0), once: vs-run gives it to the sim (c_psi_m_at_start: where the still marker is
# placed) and to the recogniser (start_c_psi_m: used only by initial_population start, vs-run --preset paper)
start_c_psi_m: [0.0, 0.070, 1.300, 0.0, 0.0, 0.0]
goal: {mode: sinusoid, amplitude: 0.1, period: 40.0, y: 0.070, z: 1.300}
record: {images: all}
nodes:
  sim:
    executable: vs-sim
    params:
      marker_source: param
  recognition:
    executable: vs-recognition
    params:
      markers: true  # /recognition/markers for Foxglove / RViz (model, GA population, MFF prediction)
  servo:
    executable: vs-servo
    params:
      goal_mode: sinusoid
      sinusoid_amplitude: 0.1
      sinusoid_period: 40.0
      sinusoid_y: 0.070
      sinusoid_z: 1.300
