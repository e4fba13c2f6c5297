<?xml version="1.0"?>
<package format="3">
  <name>fruitpack_bringup</name>
  <version>0.1.0</version>
  <description>Launch files and the parameter YAML of fruitpack: the robot on one machine now; the simulation, the rt and gpu halves and the two-machine launch as the system grows.</description>
  <maintainer email="fruitpack@example.org">fruitpack developers</maintainer>
  <license>Apache-2.0</license>

  <buildtool_depend>catkin</buildtool_depend>
  <exec_depend>fruitpack_description</exec_depend>
  <test_depend>roslaunch</test_depend>
</package>
