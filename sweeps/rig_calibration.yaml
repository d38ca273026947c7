# The rig's calibration condition (issue #30 item 2): E2, T = 60 s, without MFF, the paper preset, on the paper
# rig, over the mount's natural frequency and damping; the figures Table 3 reports for that row
# (F-bar and the six RMS errors) per condition, over 3 seeds:
#   vs-run sweep sweeps/rig_calibration.yaml --jobs 2
#   .venv/bin/python scripts/rig_calibration.py fit runs/sweeps/rig_calibration/sweep.json   (scripts/rig_calibration.py)
name: rig_calibration
scenario: e2_dynamic
preset: paper
mff: [off]
set:
  rig: paper
  duration: 60
  nodes.servo.params.sinusoid_period: 60.0
  goal.period: 60.0
grid:
  nodes.sim.params.rig_mount_frequency: [4.0, 8.0, 16.0]
  nodes.sim.params.rig_mount_damping: [0.02, 0.1]
seeds: [1, 2, 3]
report: [fitness_mean, hand_error.rms_whole.x, hand_error.rms_whole.y, hand_error.rms_whole.z, hand_error.rms_whole.eps1, hand_error.rms_whole.eps2, hand_error.rms_whole.eps3]
