scour_sim:
  ros__parameters:
    realtime_factor: 20.0
scour_locator:
  ros__parameters:
    offline_after_s: 2.0
