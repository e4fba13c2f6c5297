<?xml version="1.0"?>
<package format="3">
  <name>fruitpack_control</name>
  <version>0.1.0</version>
  <description>The hardware side of the Panda's joint-velocity interface: a ros_control controller (GuardedVelocityController) that, unlike JointGroupVelocityController, brakes to zero within Franka's limits when its command stops coming. Built only where controller_interface, hardware_interface, pluginlib and realtime_tools are installed (franka_ros machines); its logic is fruitpack::VelocityCommandGuard in the C++ core.</description>
  <maintainer email="fruitpack@example.org">fruitpack developers</maintainer>
  <license>Apache-2.0</license>

  <buildtool_depend>catkin</buildtool_depend>
  <depend>roscpp</depend>
  <depend>std_msgs</depend>
  <!-- On the rt machine with franka_ros; absent on Debian, where the plugin is skipped. -->
  <depend>controller_interface</depend>
  <depend>hardware_interface</depend>
  <depend>pluginlib</depend>
  <depend>realtime_tools</depend>
  <exec_depend>controller_manager</exec_depend>

  <export>
    <controller_interface plugin="${prefix}/fruitpack_control_plugins.xml"/>
  </export>
</package>
