cmake_minimum_required(VERSION 3.16)
project(fruitpack_sim)

find_package(catkin REQUIRED)
catkin_package()

catkin_install_python(PROGRAMS scripts/sim_node DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
install(DIRECTORY config launch DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})

if(CATKIN_ENABLE_TESTING)
  find_package(rostest REQUIRED)
  add_rostest(test/sim_interface.test)
  add_rostest(test/sim_no_timeout.test)
  add_rostest(test/sim_gripper.test)
  add_rostest(test/sim_lockstep.test)
endif()
