# The closed loop's bias with a still target at the goal, 0.9 m (E1's and E3's goal; issue #28 item 2): the hand
# starts at the goal and holds; hand_error.mean_steady is the true hand pose's mean offset from it
#   vs-run sweep sweeps/loop_bias_0.9m.yaml --jobs 2
name: loop_bias_0.9m
scenario: e1_step
preset: [paper, suite]
mff: off
set:
  duration: 20
  start_c_psi_m: [0.0, 0.010, 0.900, 0.0, 0.0, 0.0]
seeds: [1, 2, 3]
report: [hand_error.mean_steady.x, hand_error.mean_steady.y, hand_error.mean_steady.z, hand_error.mean_steady.eps1, hand_error.rms_steady.y, estimates.invalid_fraction, fitness_mean]
