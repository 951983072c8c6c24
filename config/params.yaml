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
    false_alarm_rate: 0.001  # per healthy pass; sets the alarm threshold (Student-t, Šidák over 4 modes)
    persist: 1               # consecutive alarming passes before an alert
/**:
  ros__parameters: {}
