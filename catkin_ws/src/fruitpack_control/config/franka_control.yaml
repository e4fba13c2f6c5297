# franka_control_node's collision behaviour, with franka_control's own key names so that the
# hardware launch can pass this file to franka_control_node as it is, and the sim's Panda model
# (fruitpack.sim.franka_safety) reads the same figures: one source for both.
# Values: franka_control/config/franka_control_node.yaml defaults (../shared/reference/facts.md
# section 2: all four torque lists and all four force lists equal). Torques in Nm per joint;
# forces/torques at the stiffness frame K: [Fx Fy Fz (N), Tx Ty Tz (Nm)].
# A reflex stops the arm when an estimated external torque or wrench component passes an
# upper threshold; the lower thresholds only raise the contact flags.
collision_config:
  lower_torque_thresholds_acceleration: [20.0, 20.0, 18.0, 18.0, 16.0, 14.0, 12.0]
  upper_torque_thresholds_acceleration: [20.0, 20.0, 18.0, 18.0, 16.0, 14.0, 12.0]
  lower_torque_thresholds_nominal: [20.0, 20.0, 18.0, 18.0, 16.0, 14.0, 12.0]
  upper_torque_thresholds_nominal: [20.0, 20.0, 18.0, 18.0, 16.0, 14.0, 12.0]
  lower_force_thresholds_acceleration: [20.0, 20.0, 20.0, 25.0, 25.0, 25.0]
  upper_force_thresholds_acceleration: [20.0, 20.0, 20.0, 25.0, 25.0, 25.0]
  lower_force_thresholds_nominal: [20.0, 20.0, 20.0, 25.0, 25.0, 25.0]
  upper_force_thresholds_nominal: [20.0, 20.0, 20.0, 25.0, 25.0, 25.0]
