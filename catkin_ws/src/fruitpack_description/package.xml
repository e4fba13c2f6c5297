<?xml version="1.0"?>
<package format="3">
  <name>fruitpack_description</name>
  <version>0.1.0</version>
  <description>The Franka Panda with soft fingers as one URDF generated from Franka's kinematic parameters and the gripper YAML, the nominal hand-eye calibration, and the launch file that publishes both on TF.</description>
  <maintainer email="fruitpack@example.org">fruitpack developers</maintainer>
  <license>Apache-2.0</license>

  <buildtool_depend>catkin</buildtool_depend>

  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>robot_state_publisher</exec_depend>
  <exec_depend>rospy</exec_depend>
  <exec_depend>tf2_ros</exec_depend>

  <test_depend>roscpp</test_depend>
  <test_depend>rostest</test_depend>
  <test_depend>sensor_msgs</test_depend>
  <test_depend>tf2_ros</test_depend>
</package>
