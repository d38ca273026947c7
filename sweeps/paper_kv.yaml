# The paper preset's K_V (Eq. 10-11, k_vp = k_vo: the PD controller's rate gains), chosen once on E1 with and
# without MFF (issue #28 item 1); vs_bringup/presets.py's PAPER_K_V and docs/DEVIATIONS.md quote the result:
#   vs-run sweep sweeps/paper_kv.yaml --jobs 2
name: paper_kv
scenario: e1_step
preset: paper
mff: [off, hand]
set:
  duration: 40
grid:
  nodes.servo.params.k_vp,nodes.servo.params.k_vo: [0.0, 0.1, 0.3]
seeds: [1, 2, 3]
report: [settling.all_s, settling.position_s, hand_error.oscillation.band_exits, hand_error.overshoot_position_mm, hand_error.rms_steady.x, estimates.invalid_fraction, fitness_mean]
