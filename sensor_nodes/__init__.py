"""Per-sensor nodes: measurement noise at a set SNR and vehicle-departure detection."""
