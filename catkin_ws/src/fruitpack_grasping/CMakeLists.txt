cmake_minimum_required(VERSION 3.16)
project(fruitpack_grasping)

find_package(catkin REQUIRED COMPONENTS diagnostic_updater dynamic_reconfigure fruitpack_msgs roscpp sensor_msgs)
# The C++ core, built once by src_cpp and linked here (not copied).
find_package(fruitpack_core CONFIG REQUIRED)

generate_dynamic_reconfigure_options(cfg/GraspDetector.cfg)
catkin_package(CATKIN_DEPENDS diagnostic_updater dynamic_reconfigure fruitpack_msgs roscpp sensor_msgs)

add_executable(collision_scoring_node src/collision_scoring_node.cpp)
target_include_directories(collision_scoring_node SYSTEM PRIVATE ${catkin_INCLUDE_DIRS})
target_link_libraries(collision_scoring_node fruitpack::core ${catkin_LIBRARIES})
add_dependencies(collision_scoring_node ${catkin_EXPORTED_TARGETS})
fruitpack_set_compile_options(collision_scoring_node)

install(TARGETS collision_scoring_node RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
catkin_install_python(PROGRAMS scripts/grasp_detector DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
install(DIRECTORY launch DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})

if(CATKIN_ENABLE_TESTING)
  find_package(rostest REQUIRED)
  find_package(roslaunch REQUIRED)
  roslaunch_add_file_check(launch)
  add_rostest(test/grasping.test DEPENDENCIES collision_scoring_node)
endif()
