scour_locator:
  ros__parameters:
    window_s: 6.0
