<?xml version="1.0"?>
<package format="3">
  <name>fruitpack_grasping</name>
  <version>0.1.0</version>
  <description>fruitpack's grasping nodes: collision scoring of grasp candidates on the rt machine (C++), grasp detection and selection on the gpu machine (Python, generator chosen by parameter).</description>
  <maintainer email="fruitpack@example.org">fruitpack developers</maintainer>
  <license>Apache-2.0</license>

  <buildtool_depend>catkin</buildtool_depend>
  <depend>diagnostic_updater</depend>
  <depend>dynamic_reconfigure</depend>
  <depend>fruitpack_msgs</depend>
  <depend>roscpp</depend>
  <depend>sensor_msgs</depend>
  <exec_depend>fruitpack_ros</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>fruitpack_description</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>rospy</exec_depend>
  <exec_depend>tf2_ros</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <test_depend>fruitpack_ros</test_depend>
  <test_depend>fruitpack_perception</test_depend>
  <test_depend>fruitpack_sim</test_depend>
  <test_depend>roslaunch</test_depend>
  <test_depend>rostest</test_depend>
</package>
