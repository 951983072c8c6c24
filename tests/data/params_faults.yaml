scour_sim:
  ros__parameters:
    realtime_factor: 10.0
scour_locator:
  ros__parameters:
    window_s: 6.0
    offline_after_s: 1.5
