# Every modal estimate of one free-vibration window.
std_msgs/Header header
uint32 pass_id
float64 window_start_s
float64 window_end_s
# False when the window was flagged (gap, NaN, too short) and not used; reason says why.
bool window_ok
string reason
ModalEstimate[] estimates
