# A joint-space plan from the iLQR planner: knots at dt, row-major arrays.
float64 dt              # s between knots
int32 knots             # N: controls; states hold N + 1 rows
float64[] states        # (N + 1) x 7 joint positions [rad]
float64[] controls      # N x 7 joint velocities [rad/s]
float64[] gains         # N x 7 x 7 feedback gains (row-major), or empty
