# The joint-velocity controller's loop statistics, published at 1 Hz.
std_msgs/Header header
string mode                 # idle | tracking | stopping
string loop                 # lockstep (one cycle per joint state) | realtime (wall-clock 1 kHz)
float64 period_p50_ms
float64 period_p99_ms
float64 period_max_ms
float64 compute_p99_ms
uint64 cycles
uint64 overruns             # periods longer than twice the nominal one
uint64 stale_stops          # stops because joint states went stale
bool estop
string last_stop_reason
float64 last_stop_duration_ms  # control time from the start of the last stop ramp to zero command
float64 last_stop_bound_ms     # the SPEC bound for that stop: max_j |v|/a_max + a_max/j_max + 2 ms
