cmake_minimum_required(VERSION 3.16)
project(fruitpack_description)

find_package(catkin REQUIRED)
catkin_package()

catkin_install_python(PROGRAMS scripts/hand_eye_publisher
  DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
install(DIRECTORY config launch urdf DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})

if(CATKIN_ENABLE_TESTING)
  find_package(rostest REQUIRED)
  find_package(roscpp REQUIRED)
  find_package(sensor_msgs REQUIRED)
  find_package(tf2_ros REQUIRED)
  # The C++ core, built once by src_cpp and linked here (not copied).
  find_package(fruitpack_core CONFIG REQUIRED)
  add_rostest_gtest(test_tf_matches_kinematics test/tf_matches_kinematics.test test/test_tf_matches_kinematics.cpp)
  target_include_directories(test_tf_matches_kinematics SYSTEM PRIVATE
    ${roscpp_INCLUDE_DIRS} ${sensor_msgs_INCLUDE_DIRS} ${tf2_ros_INCLUDE_DIRS})
  target_link_libraries(test_tf_matches_kinematics fruitpack::core
    ${roscpp_LIBRARIES} ${tf2_ros_LIBRARIES} ${GTEST_LIBRARIES})
  fruitpack_set_compile_options(test_tf_matches_kinematics)
endif()
