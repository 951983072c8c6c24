seed: 11
free_vibration_s: 32
snr: 5
baseline_passes: 3
passes:
  - {speed_kmh: 40, road_class: A}
  - {speed_kmh: 90, road_class: C}
  - {speed_kmh: 60, road_class: B}
  - {speed_kmh: 30, road_class: C}
  - {speed_kmh: 100, road_class: A}
  - {speed_kmh: 70, road_class: B}
