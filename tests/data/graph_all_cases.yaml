# Three healthy baseline passes, a healthy check pass, then 5 m scour at A, B, C and D.
seed: 7
free_vibration_s: 32
snr: {S1: 20, S2: 10, S3: 5, S4: 10}
baseline_passes: 3
passes:
  - {speed_kmh: 30, road_class: A}
  - {speed_kmh: 60, road_class: B}
  - {speed_kmh: 100, road_class: C}
  - {speed_kmh: 50, road_class: A}
  - {speed_kmh: 60, road_class: A, scour: {lhs: 5.0}}
  - {speed_kmh: 100, road_class: B, scour: {pier: 5.0}}
  - {speed_kmh: 30, road_class: C, scour: {rhs: 5.0}}
  - {speed_kmh: 80, road_class: A, scour: {lhs: 5.0, pier: 5.0, rhs: 5.0}}
