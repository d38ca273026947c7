# The paper preset's K_V (k_vp = k_vo) on the still camera at E2's pose (issue #28 items 1-2): the rate term feeds
# the estimates' frame-to-frame noise into the hand's motion; a K_V that loses the still marker is ruled out
#   vs-run sweep sweeps/paper_kv_still.yaml --jobs 2
name: paper_kv_still
scenario: e2_dynamic
preset: paper
mff: off
set:
  duration: 20
  goal.amplitude: 0.0
  nodes.servo.params.sinusoid_amplitude: 0.0
grid:
  nodes.servo.params.k_vp,nodes.servo.params.k_vo: [0.0, 0.1, 0.3]
seeds: [1, 2, 3]
report: [estimates.invalid_fraction, fitness_mean, hand_error.rms_whole.x, hand_error.rms_whole.y, hand_error.rms_whole.z, hand_error.mean_steady.y]
