# One tracked mode identified at one sensor in one free-vibration window.
string sensor_id
# M1, M4, M5 or M6
string mode
float64 frequency_hz
float64 damping_ratio
# 0..1; how well the identification fits
float64 quality
# Shift from the baseline, % (NaN while the baseline is being learnt)
float64 shift_percent
bool valid
# This window's own 1σ frequency uncertainty, Hz (NaN: unknown, e.g. FFT)
float64 sigma_hz
# Standardised shift against the baseline (Student-t on a healthy bridge; NaN while learning)
float64 z
