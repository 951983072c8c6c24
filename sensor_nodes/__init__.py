"""Per-sensor nodes: a real accelerometer's noise (µg/√Hz or an SNR), range, ADC and clock, and the
vehicle's departure read from the signal."""
