cmake_minimum_required(VERSION 3.16)
project(fruitpack_bringup)

find_package(catkin REQUIRED COMPONENTS dynamic_reconfigure)
# The picking loop's operator tunables (cfg/Loop.cfg): a Python module for the node.
generate_dynamic_reconfigure_options(cfg/Loop.cfg)
catkin_package(CATKIN_DEPENDS dynamic_reconfigure)

catkin_install_python(PROGRAMS scripts/picking_loop scripts/episode_recorder scripts/shift_operator scripts/hand_eye_calibrator
  scripts/diagnostics_aggregator scripts/workcell_markers DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
install(PROGRAMS env_loader.sh DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
install(DIRECTORY launch DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
install(DIRECTORY rviz DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})

if(CATKIN_ENABLE_TESTING)
  find_package(roslaunch REQUIRED)
  # fruitpack_hardware's hw.launch (rt.launch's franka branch includes it) needs franka_ros, ros_control
  # and realsense2_camera, which only a lab's machines have: the file checks run with the
  # defaults (robot:=sim), and tests/test_hw_launch.py checks hw.launch against stand-ins.
  foreach(launch_file sim.launch rt.launch gpu.launch two_machines.launch robot.launch calibration.launch record.launch)
    roslaunch_add_file_check(launch/${launch_file})
  endforeach()
  find_package(rostest REQUIRED)
  add_rostest(test/picking_loop_sim.test)  # the end-to-end episode: 3 apples into 3 cells
endif()
