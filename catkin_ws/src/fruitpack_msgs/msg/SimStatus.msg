# The simulation's health, published at 1 Hz on /sim/status.
std_msgs/Header header
string scene                     # fruit/count/seed
float64 real_time_factor         # sim seconds per wall second over the last period
uint64 steps
uint64 lockstep_misses           # steps that went on without a fresh stamped command
uint64 rejected_commands         # malformed or over-limit commands dropped
float64 last_command_time        # sim time of the last accepted joint command [s], -1 if none
uint64 arm_contact_steps         # steps with the arm, hand or camera (not base, not fingers) touching table, crate or tray
string last_arm_contact          # robot geom / workcell geom of the latest such contact
bool paused
string[] active_faults
