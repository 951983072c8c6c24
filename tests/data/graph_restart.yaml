# A locator killed after learning its baseline must come back with that baseline (not learn a new
# one from whatever the bridge is by then): three baseline passes, eight healthy (the kill comes
# after pass 3; a restart takes 3-6 s, ~3 passes at this pace: the new life has joined by pass 11),
# then 5 m of pier scour.
seed: 11
free_vibration_s: 8
snr: 10
baseline_passes: 3
passes:
  - {speed_kmh: 100, road_class: A}
  - {speed_kmh: 80, road_class: A}
  - {speed_kmh: 90, road_class: A}
  - {speed_kmh: 100, road_class: A}
  - {speed_kmh: 90, road_class: A}
  - {speed_kmh: 100, road_class: A}
  - {speed_kmh: 90, road_class: A}
  - {speed_kmh: 100, road_class: A}
  - {speed_kmh: 90, road_class: A}
  - {speed_kmh: 100, road_class: A}
  - {speed_kmh: 90, road_class: A}
  - {speed_kmh: 100, road_class: A, scour: {pier: 5.0}}
