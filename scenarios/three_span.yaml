# The three-span example bridge (bridges/three_span_instrumented.yaml: the sensors `scourwatch
# design` proposed) through the whole graph: ten healthy passes, trucks both ways, teach the
# locator its baseline; two healthy passes must raise nothing; then 2 m of scour at the second
# pier (p2). A support's local mode rings only after a truck left near it (docs/bridges.md), so
# the scoured passes run left to right, leaving over p2 and the east abutment.
bridge: ../bridges/three_span_instrumented.yaml
seed: 2805
dt: 0.001
free_vibration_s: 32
noise_density_ug: 1      # µg/√Hz, every sensor (a seismic-class accelerometer)
baseline_passes: 10
passes:
  - {speed_kmh: 40, road_class: A}
  - {speed_kmh: 70, road_class: B, direction: right_to_left}
  - {speed_kmh: 90, road_class: A}
  - {speed_kmh: 55, road_class: B, direction: right_to_left}
  - {speed_kmh: 35, road_class: A}
  - {speed_kmh: 80, road_class: A, direction: right_to_left}
  - {speed_kmh: 60, road_class: B}
  - {speed_kmh: 45, road_class: A, direction: right_to_left}
  - {speed_kmh: 100, road_class: B}
  - {speed_kmh: 65, road_class: A, direction: right_to_left}
  - {speed_kmh: 50, road_class: A}
  - {speed_kmh: 75, road_class: B, direction: right_to_left}
  - {speed_kmh: 60, road_class: A, scour: {p2: 2.0}}
  - {speed_kmh: 40, road_class: B, scour: {p2: 2.0}}
