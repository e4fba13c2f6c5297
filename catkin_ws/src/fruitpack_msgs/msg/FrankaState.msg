# /franka_state_controller/franka_states as the sim publishes it: the fields of
# franka_msgs/FrankaState that fruitpack reads, under the same names, units and frames
# (a subset, so not wire-compatible with franka_msgs: on hardware the loop subscribes to
# franka_msgs/FrankaState, whose fields of the same names it reads).
std_msgs/Header header
float64[7] q                      # rad
float64[7] dq                     # rad/s
float64[7] tau_J                  # Nm, the joints' motor torques (gravity load included)
float64[7] tau_ext_hat_filtered   # Nm, estimated external torques, filtered
float64[6] O_F_ext_hat_K          # N, Nm, estimated external wrench at K, base axes
float64[7] joint_contact          # 1 where |tau_ext| is over the lower torque threshold
float64[7] joint_collision        # 1 where it was over the upper one at the last reflex
float64[6] cartesian_contact
float64[6] cartesian_collision
uint8 ROBOT_MODE_OTHER=0
uint8 ROBOT_MODE_IDLE=1
uint8 ROBOT_MODE_MOVE=2
uint8 ROBOT_MODE_GUIDING=3
uint8 ROBOT_MODE_REFLEX=4
uint8 ROBOT_MODE_USER_STOPPED=5
uint8 ROBOT_MODE_AUTOMATIC_ERROR_RECOVERY=6
uint8 robot_mode
FrankaErrors current_errors
FrankaErrors last_motion_errors
