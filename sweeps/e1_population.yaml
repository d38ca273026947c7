# E1 with and without MFF at three GA population sizes, 5 seeds each (30 runs):
#   vs-run sweep sweeps/e1_population.yaml --jobs 2            (this host)
#   vs-run sweep sweeps/e1_population.yaml --scheduler tcp://HOST:8786   (a Dask cluster)
name: e1_population
scenario: e1_step
preset: suite
mff: [off, hand]
set:
  duration: 20
grid:
  nodes.recognition.params.population: [50, 100, 200]
seeds: [1, 2, 3, 4, 5]
report: [fitness_mean, estimates.invalid_fraction, settling.all_s, hand_error.rms_whole.x, hand_error.rms_whole.y, hand_error.rms_whole.z]
