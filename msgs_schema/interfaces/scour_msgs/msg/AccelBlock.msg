# Consecutive horizontal accelerations of one sensor at the integration rate.
# header.stamp is the (sim) time of the first sample; header.frame_id is the sensor id.
std_msgs/Header header
string sensor_id
uint32 pass_id
# Index of the first sample within the pass (0 = the pass's first sample); gaps show as jumps.
uint64 first_index
float64 sample_rate_hz
# m/s^2, horizontal (longitudinal)
float64[] accel
# Set by the sensor node on every block of the pass from the one in which it detected the
# vehicle's departure (-1 before; the sim's raw blocks always -1). In-band, so a consumer sees a
# sensor's departure in order with its samples, whatever the timing between topics.
int64 departure_index -1
int64 departure_detected_at -1
