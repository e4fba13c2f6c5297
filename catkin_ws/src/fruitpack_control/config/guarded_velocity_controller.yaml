# ros_control controllers for hw.launch (controller:=guarded, the default). Named
# joint_velocity_controller so that it takes /joint_velocity_controller/command (SPEC), as the
# plain one would. Limits: position and velocity from robot_description, acceleration and jerk
# from /fruitpack/robot (panda_kinematics.yaml), the same ones fruitpack's controller uses.
joint_velocity_controller:
  type: fruitpack_control/GuardedVelocityController
  joints: [panda_joint1, panda_joint2, panda_joint3, panda_joint4, panda_joint5, panda_joint6, panda_joint7]
  command_timeout: 0.02    # s without a command, then brake to zero (SPEC's sim driver default)
  position_margin: 0.02    # rad kept clear of each position limit
