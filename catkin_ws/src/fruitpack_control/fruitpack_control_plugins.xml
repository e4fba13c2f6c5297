<library path="lib/libfruitpack_control">
  <class name="fruitpack_control/GuardedVelocityController" type="fruitpack_control::GuardedVelocityController"
         base_class_type="controller_interface::ControllerBase">
    <description>Joint-velocity controller with a command timeout: writes the latest command within the velocity,
      acceleration, jerk and position limits and brakes to zero when no command has arrived for command_timeout s.
      Takes std_msgs/Float64MultiArray on ~command like JointGroupVelocityController.</description>
  </class>
</library>
