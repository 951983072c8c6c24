# The committed sample bag (make sample-bag): one healthy pass for the baseline, then 5 m pier scour.
seed: 3
free_vibration_s: 8
snr: 10
baseline_passes: 1
passes:
  - {speed_kmh: 100, road_class: A}
  - {speed_kmh: 100, road_class: A, scour: {pier: 5.0}}
