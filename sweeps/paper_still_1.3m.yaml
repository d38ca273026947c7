# The paper preset on the still camera at E2's pose, 1.3 m (issue #28 item 2): the hand starts at the goal with a still
# target; the goal is the hand within 5 mm (RMS x, y, z) of where it started and, after acquisition, >= 98 % of
# the frames with an estimate within 5 mm and 0.005 of the truth (recognition.near)
#   vs-run sweep sweeps/paper_still_1.3m.yaml --jobs 2
name: paper_still_1.3m
scenario: e2_dynamic
preset: paper
mff: off
set:
  duration: 20
  goal.amplitude: 0.0
  nodes.servo.params.sinusoid_amplitude: 0.0
seeds: [1, 2, 3, 4, 5]
report: [hand_error.rms_whole.x, hand_error.rms_whole.y, hand_error.rms_whole.z, recognition.near.acquired_s, recognition.near.fraction_after_acquisition, estimates.invalid_fraction, fitness_mean, fitness_mean_steady]
