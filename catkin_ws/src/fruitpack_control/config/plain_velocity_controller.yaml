# hw.launch controller:=plain: ros_controllers' JointGroupVelocityController. It keeps its last
# command for ever if fruitpack's controller dies or the link drops: only for supervised tests
# with the e-stop in hand (docs/hardware.md).
joint_velocity_controller:
  type: velocity_controllers/JointGroupVelocityController
  joints: [panda_joint1, panda_joint2, panda_joint3, panda_joint4, panda_joint5, panda_joint6, panda_joint7]
