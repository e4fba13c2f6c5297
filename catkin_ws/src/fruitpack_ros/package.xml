<?xml version="1.0"?>
<package format="3">
  <name>fruitpack_ros</name>
  <version>0.1.0</version>
  <description>fruitpack's ROS-side Python outside the nodes: probes of the pipeline's dependencies, putting the simulated arm somewhere, and the hand-eye calibration and its check driven through running nodes. The ROS-free core (src_py/fruitpack) imports no rospy.</description>
  <maintainer email="fruitpack@example.org">fruitpack developers</maintainer>
  <license>Apache-2.0</license>

  <buildtool_depend>catkin</buildtool_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>diagnostic_updater</exec_depend>
  <exec_depend>actionlib</exec_depend>
  <exec_depend>fruitpack_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>rosgraph</exec_depend>
  <exec_depend>rosbag</exec_depend>
  <exec_depend>tf2_ros</exec_depend>
  <exec_depend>rospy</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
</package>
