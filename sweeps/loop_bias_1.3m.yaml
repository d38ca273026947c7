# The closed loop's bias with a still target at the goal, 1.3 m (E2's start pose, the reproduction's still-camera
# condition; issue #28 item 2): hand_error.mean_steady is the true hand pose's mean offset from the goal
#   vs-run sweep sweeps/loop_bias_1.3m.yaml --jobs 2
name: loop_bias_1.3m
scenario: e2_dynamic
preset: [paper, suite]
mff: off
set:
  duration: 20
  goal.amplitude: 0.0
  nodes.servo.params.sinusoid_amplitude: 0.0
seeds: [1, 2, 3]
report: [hand_error.mean_steady.x, hand_error.mean_steady.y, hand_error.mean_steady.z, hand_error.mean_steady.eps1, hand_error.rms_steady.y, estimates.invalid_fraction, fitness_mean]
