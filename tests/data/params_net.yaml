scour_sim:
  ros__parameters:
    realtime_factor: 10.0
    wait_for_subscribers_s: 120.0
scour_locator:
  ros__parameters:
    window_s: 6.0
    offline_after_s: 3.0
