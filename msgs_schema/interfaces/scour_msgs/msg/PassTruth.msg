# Ground truth of one pass (tests and studies only; nodes never read it).
std_msgs/Header header
uint32 pass_id
float64 speed_kmh
string road_class
uint32 seed
float64 scour_lhs_m
float64 scour_pier_m
float64 scour_rhs_m
float64 front_enters_s
float64 rear_leaves_s
uint64 n_samples
float64 sample_rate_hz
