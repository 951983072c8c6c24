# Issue 12: every pair of supports scoured together, at 2 m and at 3 m, after only 3 baseline passes.
seed: 23
free_vibration_s: 32
snr: 10
baseline_passes: 3
passes:
  - {speed_kmh: 40, road_class: A}
  - {speed_kmh: 90, road_class: B}
  - {speed_kmh: 60, road_class: A}
  - {speed_kmh: 50, road_class: B, scour: {lhs: 2.0, pier: 2.0}}
  - {speed_kmh: 70, road_class: A, scour: {lhs: 2.0, rhs: 2.0}}
  - {speed_kmh: 80, road_class: B, scour: {pier: 2.0, rhs: 2.0}}
  - {speed_kmh: 45, road_class: A, scour: {lhs: 3.0, pier: 3.0}}
  - {speed_kmh: 65, road_class: B, scour: {lhs: 3.0, rhs: 3.0}}
  - {speed_kmh: 85, road_class: A, scour: {pier: 3.0, rhs: 3.0}}
