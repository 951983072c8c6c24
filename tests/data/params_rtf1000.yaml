# Issue 18: the sim at 1000× real time — far beyond what the graph takes; back-pressure must hold it.
scour_sim:
  ros__parameters:
    realtime_factor: 1000.0
