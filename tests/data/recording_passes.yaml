# The world a field recording is made of (tests/graph/test_locate_graph.py): three healthy passes
# teach the baseline, a fourth healthy one must raise nothing, two over 5 m of pier scour. The
# sensors' white noise (1 µg/√Hz) is what the test adds to the recording with numpy.
seed: 2920
dt: 0.001
free_vibration_s: 32
noise_density_ug: 1.0
baseline_passes: 3
passes:
  - {speed_kmh: 30, road_class: A}
  - {speed_kmh: 60, road_class: B}
  - {speed_kmh: 100, road_class: A}
  - {speed_kmh: 45, road_class: B}
  - {speed_kmh: 60, road_class: B, scour: {pier: 5.0}}
  - {speed_kmh: 80, road_class: A, scour: {pier: 5.0}}
