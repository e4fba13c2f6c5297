# The robot's error flags that fruitpack's sim raises and its loop reads; the names are those
# of franka_msgs/Errors (a subset of its fields).
bool joint_position_limits_violation
bool joint_velocity_violation
bool joint_reflex
bool cartesian_reflex
bool tau_j_range_violation
