# Issue 12: the bridge is not the design model (the locator is never told): soil ×1.2, deck E ×0.9.
# Three passes teach the baseline (searched ±30 % around the design model), three healthy follow.
seed: 21
free_vibration_s: 32
snr: 10
baseline_passes: 3
truth: {soil_stiffness_factor: 1.2, deck_E_factor: 0.9}
passes:
  - {speed_kmh: 40, road_class: A}
  - {speed_kmh: 90, road_class: C}
  - {speed_kmh: 60, road_class: B}
  - {speed_kmh: 30, road_class: C}
  - {speed_kmh: 100, road_class: A}
  - {speed_kmh: 70, road_class: B}
