<?xml version="1.0"?>
<package format="3">
  <name>fruitpack_bringup</name>
  <version>0.1.0</version>
  <description>fruitpack's parameter YAML, the picking loop node and the launch files: the simulation on one machine, the rt and gpu halves, and both machines from one launch.</description>
  <maintainer email="fruitpack@example.org">fruitpack developers</maintainer>
  <license>Apache-2.0</license>

  <buildtool_depend>catkin</buildtool_depend>
  <depend>dynamic_reconfigure</depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>actionlib</exec_depend>
  <exec_depend>fruitpack_description</exec_depend>
  <exec_depend>fruitpack_msgs</exec_depend>
  <exec_depend>fruitpack_ros</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>rosbag</exec_depend>
  <exec_depend>rospy</exec_depend>
  <exec_depend>rviz</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>tf2_ros</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>fruitpack_control</exec_depend>
  <exec_depend>fruitpack_grasping</exec_depend>
  <exec_depend>fruitpack_motion</exec_depend>
  <exec_depend>fruitpack_perception</exec_depend>
  <exec_depend>fruitpack_sim</exec_depend>
  <test_depend>roslaunch</test_depend>
  <test_depend>rostest</test_depend>
</package>
