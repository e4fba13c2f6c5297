<?xml version="1.0"?>
<package format="3">
  <name>fruitpack_motion</name>
  <version>0.1.0</version>
  <description>The rt machine's motion nodes: the iLQR planner service for the picking loop's four trajectories and the 1 kHz joint-velocity controller with its plan-execution action, both thin over fruitpack's C++ core.</description>
  <maintainer email="fruitpack@example.org">fruitpack developers</maintainer>
  <license>Apache-2.0</license>

  <buildtool_depend>catkin</buildtool_depend>
  <depend>diagnostic_updater</depend>
  <depend>actionlib</depend>
  <depend>dynamic_reconfigure</depend>
  <depend>fruitpack_msgs</depend>
  <depend>geometry_msgs</depend>
  <depend>roscpp</depend>
  <depend>sensor_msgs</depend>
  <depend>std_msgs</depend>
  <depend>tf2_ros</depend>
  <exec_depend>fruitpack_description</exec_depend>
  <test_depend>fruitpack_sim</test_depend>
  <test_depend>rostest</test_depend>
  <test_depend>std_srvs</test_depend>
</package>
