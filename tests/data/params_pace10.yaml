# The sim at 10× real time: after the first alert the graph stays up for the three passes left
# (≈ 45 s of bridge time each, ≈ 13 s of wall time), longer than a late joiner (`scourwatch echo`,
# the example subscriber) takes to start and find the locator even on a loaded machine (at the
# default 40× the graph had gone within ≈ 4 s, and a late echo on a busy machine heard nothing).
scour_sim:
  ros__parameters:
    realtime_factor: 10.0
