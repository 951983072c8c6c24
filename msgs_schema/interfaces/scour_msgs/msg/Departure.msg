# A sensor node's detection, from its own signal alone, that the vehicle has left the bridge.
std_msgs/Header header
string sensor_id
uint32 pass_id
# Pass-relative time of the departure (s) and the sample index it corresponds to.
float64 departure_time_s
uint64 sample_index
# The sample at which the detection was made (sample_index + latency).
uint64 detected_at_index
# 0..1
float64 confidence
