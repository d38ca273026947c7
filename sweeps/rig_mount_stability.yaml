# Where the paper rig's compliant camera mount lets the loop stay stable (issue #30): E2, T = 60 s, without MFF, the
# paper preset on the paper rig, over the mount's natural frequency and damping (0 Hz: a rigid mount, the rig's
# other effects only). A soft mount turns the head by about dv / (lever * omega_n) at each step of the hand's
# velocity; the servo answers the image motion that follows, and below some frequency that loop grows.
#   vs-run sweep sweeps/rig_mount_stability.yaml --jobs 2
name: rig_mount_stability
scenario: e2_dynamic
preset: paper
mff: [off]
set:
  rig: paper
  duration: 20
  nodes.servo.params.sinusoid_period: 60.0
  goal.period: 60.0
grid:
  nodes.sim.params.rig_mount_frequency: [0.0, 8.0, 16.0, 20.0, 24.0, 32.0]
  nodes.sim.params.rig_mount_damping: [0.05, 0.2]
seeds: [1, 2]
report: [fitness_mean, estimates.invalid_fraction, hand_error.rms_whole.x, hand_error.rms_whole.y, hand_error.rms_whole.z, hand_error.rms_whole.eps1, hand_error.rms_whole.eps2, hand_error.rms_whole.eps3]
