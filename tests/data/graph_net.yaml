# Multi-host test (make test-net): three healthy passes teach the baseline, two more healthy passes
# (the cut-off case cuts S3's host during pass 3), then 5 m of pier scour.
seed: 7
free_vibration_s: 8
snr: 10
baseline_passes: 3
passes:
  - {speed_kmh: 100, road_class: A}
  - {speed_kmh: 80, road_class: A}
  - {speed_kmh: 90, road_class: A}
  - {speed_kmh: 100, road_class: A}
  - {speed_kmh: 90, road_class: A}
  - {speed_kmh: 100, road_class: A, scour: {pier: 5.0}}
