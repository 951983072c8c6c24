# The default scenario (make demo): three healthy passes teach the locator its baseline,
# a fourth healthy pass must raise nothing, then 5 m of scour at the pier must be located.
seed: 42
dt: 0.001
free_vibration_s: 32
snr: 10            # or per sensor: {S1: 20, S2: 10, S3: 5, S4: 10}
baseline_passes: 3
passes:
  - {speed_kmh: 30, road_class: A}
  - {speed_kmh: 60, road_class: B}
  - {speed_kmh: 100, road_class: A}
  - {speed_kmh: 45, road_class: B}
  - {speed_kmh: 60, road_class: B, scour: {pier: 5.0}}
