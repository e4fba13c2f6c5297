<?xml version="1.0"?>
<package format="3">
  <name>fruitpack_hardware</name>
  <version>0.1.0</version>
  <description>The real cell's drivers in one launch (hw.launch): franka_control with franka_gripper and fruitpack's velocity controller on the rt machine, realsense2_camera on the gpu machine. Its run dependencies are the drivers themselves, which Debian 12 does not package: setup/install-drivers-debian12.sh builds them, and `fruitpack check-hw-launch` says which are missing.</description>
  <maintainer email="fruitpack@example.org">fruitpack developers</maintainer>
  <license>Apache-2.0</license>

  <buildtool_depend>catkin</buildtool_depend>
  <!-- The drivers, at the versions setup/install-drivers-debian12.sh pins (a Panda's libfranka,
       an L515's librealsense). `fruitpack check-hw-launch` reads this list. -->
  <exec_depend>franka_control</exec_depend>
  <exec_depend>franka_gripper</exec_depend>
  <exec_depend>controller_manager</exec_depend>
  <exec_depend>realsense2_camera</exec_depend>
  <!-- fruitpack's side of the drivers -->
  <exec_depend>fruitpack_control</exec_depend>
  <exec_depend>fruitpack_description</exec_depend>
  <exec_depend>fruitpack_bringup</exec_depend>
</package>
