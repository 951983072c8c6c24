# A short scenario for process-level tests (the locator's window is cut to 6 s by params).
seed: 3
free_vibration_s: 8
snr: 10
baseline_passes: 2
passes:
  - {speed_kmh: 100, road_class: A}
  - {speed_kmh: 60, road_class: A}
  - {speed_kmh: 100, road_class: A, scour: {pier: 5.0}}
