# Issue 18: S2 (the pier-head sensor that sees M1 sharpest) is lost for the whole scenario —
# every one of its blocks is dropped from the start. M1 must come from S1, S3 and S4: the
# baseline is learnt without S2, healthy passes raise nothing, and 1 m of scour at each
# support in turn (passes 4, 6, 8) is alerted on M1 and located.
seed: 18
free_vibration_s: 32
snr: 10
baseline_passes: 3
passes:
  - {speed_kmh: 60, road_class: A}
  - {speed_kmh: 80, road_class: B}
  - {speed_kmh: 70, road_class: A}
  - {speed_kmh: 90, road_class: A}
  - {speed_kmh: 60, road_class: A, scour: {lhs: 1.0}}
  - {speed_kmh: 80, road_class: B}
  - {speed_kmh: 70, road_class: A, scour: {pier: 1.0}}
  - {speed_kmh: 90, road_class: A}
  - {speed_kmh: 100, road_class: B, scour: {rhs: 1.0}}
faults:
  - {sensor: S2, kind: gap, pass: 0, at_s: 0.0, duration_s: 1000.0}
  - {sensor: S2, kind: gap, pass: 1, at_s: 0.0, duration_s: 1000.0}
  - {sensor: S2, kind: gap, pass: 2, at_s: 0.0, duration_s: 1000.0}
  - {sensor: S2, kind: gap, pass: 3, at_s: 0.0, duration_s: 1000.0}
  - {sensor: S2, kind: gap, pass: 4, at_s: 0.0, duration_s: 1000.0}
  - {sensor: S2, kind: gap, pass: 5, at_s: 0.0, duration_s: 1000.0}
  - {sensor: S2, kind: gap, pass: 6, at_s: 0.0, duration_s: 1000.0}
  - {sensor: S2, kind: gap, pass: 7, at_s: 0.0, duration_s: 1000.0}
  - {sensor: S2, kind: gap, pass: 8, at_s: 0.0, duration_s: 1000.0}
