<?xml version="1.0"?>
<package format="3">
  <name>fruitpack_perception</name>
  <version>0.1.0</version>
  <description>fruitpack's perception nodes: cloud registration on the rt machine (depth to a filtered cloud with PCL, parameters in dynamic_reconfigure); the tray grid and fruit instance segmentation on the gpu machine.</description>
  <maintainer email="fruitpack@example.org">fruitpack developers</maintainer>
  <license>Apache-2.0</license>

  <buildtool_depend>catkin</buildtool_depend>
  <depend>diagnostic_updater</depend>
  <depend>dynamic_reconfigure</depend>
  <depend>fruitpack_msgs</depend>
  <depend>roscpp</depend>
  <depend>sensor_msgs</depend>
  <depend>tf2_ros</depend>
  <exec_depend>fruitpack_ros</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>fruitpack_description</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>rospy</exec_depend>
  <exec_depend>rviz</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <test_depend>fruitpack_sim</test_depend>
  <test_depend>fruitpack_ros</test_depend>
  <test_depend>roslaunch</test_depend>
  <test_depend>rostest</test_depend>
</package>
