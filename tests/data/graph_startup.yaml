# The start-up test's scenario (make test-startup): the whole graph up, two healthy passes (the
# baseline), down again — as short as a run that processes passes can be.
seed: 5
free_vibration_s: 8
snr: 10
baseline_passes: 2
passes:
  - {speed_kmh: 100, road_class: A}
  - {speed_kmh: 100, road_class: A}
