# Sample node parameters: scourwatch run --params config/params.yaml (node names as the launcher sets them).
scour_sim:
  ros__parameters:
    block_size: 250
    realtime_factor: 40.0
    wait_for_subscribers_s: 60.0
scour_locator:
  ros__parameters:
    window_s: 32.0
    method: pencil
    min_shift_percent: 1.5
    k_sigma: 5.0
/**:
  ros__parameters: {}
