# The committed sample bag (make sample-bag): two healthy passes for the baseline (a scatter needs two), then 5 m pier scour.
seed: 3
free_vibration_s: 8
snr: 10
baseline_passes: 2
passes:
  - {speed_kmh: 100, road_class: A}
  - {speed_kmh: 60, road_class: A}
  - {speed_kmh: 100, road_class: A, scour: {pier: 5.0}}
