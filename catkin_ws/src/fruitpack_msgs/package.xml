<?xml version="1.0"?>
<package format="3">
  <name>fruitpack_msgs</name>
  <version>0.1.0</version>
  <description>Messages, services and actions of fruitpack, including the franka_gripper move, grasp, homing and stop actions with franka_gripper's fields.</description>
  <maintainer email="fruitpack@example.org">fruitpack developers</maintainer>
  <license>Apache-2.0</license>

  <buildtool_depend>catkin</buildtool_depend>
  <build_depend>message_generation</build_depend>
  <depend>actionlib_msgs</depend>
  <depend>geometry_msgs</depend>
  <depend>sensor_msgs</depend>
  <depend>std_msgs</depend>
  <exec_depend>message_runtime</exec_depend>
</package>
