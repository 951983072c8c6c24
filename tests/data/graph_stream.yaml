# Five minutes of mixed traffic at 300 vehicles/h, healthy (tests/graph/test_stream_graph.py).
seed: 21
traffic:
  duration_s: 300
  vehicles_per_hour: 300
  seed: 21
baseline_windows: 3
noise_density_ug: 1.0
