cmake_minimum_required(VERSION 3.16)
project(fruitpack_bringup)

find_package(catkin REQUIRED)
catkin_package()

catkin_install_python(PROGRAMS scripts/picking_loop scripts/episode_recorder scripts/hand_eye_calibrator DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
install(PROGRAMS env_loader.sh DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
install(DIRECTORY launch DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})

if(CATKIN_ENABLE_TESTING)
  find_package(roslaunch REQUIRED)
  # rt.launch's franka branch needs franka_ros and realsense2_camera, which only a lab's rt
  # machine has; the file check runs with the defaults (robot:=sim).
  roslaunch_add_file_check(launch)
  find_package(rostest REQUIRED)
  add_rostest(test/picking_loop_sim.test)  # the end-to-end episode: 3 apples into 3 cells
endif()
