<?xml version="1.0"?>
<package format="3">
  <name>fruitpack_sim</name>
  <version>0.1.0</version>
  <description>The MuJoCo simulation of the workcell behind the Panda's real ROS interface: joint states and velocity commands, franka_gripper actions, the wrist camera as realsense2_camera publishes it, /clock, ground truth under /sim/ and fault hooks.</description>
  <maintainer email="fruitpack@example.org">fruitpack developers</maintainer>
  <license>Apache-2.0</license>

  <buildtool_depend>catkin</buildtool_depend>
  <build_depend>pybind11-dev</build_depend>

  <depend>roscpp</depend>
  <exec_depend>fruitpack_ros</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <depend>sensor_msgs</depend>
  <exec_depend>actionlib</exec_depend>
  <exec_depend>fruitpack_description</exec_depend>
  <exec_depend>fruitpack_msgs</exec_depend>
  <depend>geometry_msgs</depend>
  <exec_depend>rospy</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>tf2_ros</exec_depend>

  <test_depend>rostest</test_depend>
</package>
