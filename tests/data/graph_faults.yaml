# Issue 7: every injected sensor fault in one short scenario (window cut to 6 s by params_faults.yaml).
# Passes 0-2 teach the baseline; 3, 4, 6-14 are healthy and must raise nothing whatever their
# faults (11-14 give a restarted sensor time to come back, whatever the machine's load); 5 is 5 m of pier scour and must be located despite its (repairable or missed) faults.
seed: 5
free_vibration_s: 8
snr: 10
baseline_passes: 3
passes:
  - {speed_kmh: 100, road_class: A}
  - {speed_kmh: 60, road_class: A}
  - {speed_kmh: 90, road_class: A}
  - {speed_kmh: 80, road_class: A}
  - {speed_kmh: 70, road_class: A}
  - {speed_kmh: 100, road_class: A, scour: {pier: 5.0}}
  - {speed_kmh: 90, road_class: A}
  - {speed_kmh: 100, road_class: A}
  - {speed_kmh: 100, road_class: A}
  - {speed_kmh: 90, road_class: A}
  - {speed_kmh: 100, road_class: A}
  - {speed_kmh: 100, road_class: A}
  - {speed_kmh: 90, road_class: A}
  - {speed_kmh: 100, road_class: A}
  - {speed_kmh: 100, road_class: A}
faults:
  - {sensor: S1, kind: gap, pass: 3, at_s: 9.0, duration_s: 0.5}
  - {sensor: S2, kind: nan, pass: 3, at_s: 9.5, duration_s: 0.01}
  - {sensor: S3, kind: stuck, pass: 4, at_s: 12.0, duration_s: 2.0}
  - {sensor: S4, kind: clip, pass: 4, at_s: 11.0, duration_s: 3.0, value: 0.3}
  - {sensor: S2, kind: clock_jump, pass: 4, at_s: 12.0, value: 0.5}
  - {sensor: S1, kind: out_of_order, pass: 5, at_s: 8.0}
  - {sensor: S1, kind: duplicate, pass: 5, at_s: 10.0}
  - {sensor: S3, kind: miss_departure, pass: 5}
  - {sensor: S4, kind: double_departure, pass: 5, at_s: 12.0}
  - {sensor: S2, kind: crash, pass: 6, at_s: 4.0}
