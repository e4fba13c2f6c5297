cmake_minimum_required(VERSION 3.16)
project(fruitpack_motion)

find_package(catkin REQUIRED COMPONENTS actionlib diagnostic_updater dynamic_reconfigure fruitpack_msgs geometry_msgs roscpp sensor_msgs std_msgs tf2_ros)
# The C++ core, built once by src_cpp and linked here (not copied).
find_package(fruitpack_core CONFIG REQUIRED)

generate_dynamic_reconfigure_options(cfg/Planner.cfg)
catkin_package(CATKIN_DEPENDS actionlib diagnostic_updater dynamic_reconfigure fruitpack_msgs geometry_msgs roscpp sensor_msgs std_msgs tf2_ros)

foreach(node planner_node controller_node)
  add_executable(${node} src/${node}.cpp)
  target_include_directories(${node} SYSTEM PRIVATE ${catkin_INCLUDE_DIRS})
  target_link_libraries(${node} fruitpack::core ${catkin_LIBRARIES})
  add_dependencies(${node} ${catkin_EXPORTED_TARGETS} ${PROJECT_NAME}_gencfg)
  fruitpack_set_compile_options(${node})
endforeach()

install(TARGETS controller_node planner_node RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
install(DIRECTORY launch DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})

if(CATKIN_ENABLE_TESTING)
  find_package(rostest REQUIRED)
  add_rostest(test/motion_sim.test DEPENDENCIES planner_node controller_node)
  catkin_add_gtest(test_planner_tunables test/test_planner_tunables.cpp)
  target_include_directories(test_planner_tunables SYSTEM PRIVATE ${catkin_INCLUDE_DIRS})
  target_link_libraries(test_planner_tunables fruitpack::core ${catkin_LIBRARIES} ${GTEST_MAIN_LIBRARIES})
  add_dependencies(test_planner_tunables ${PROJECT_NAME}_gencfg)
  fruitpack_set_compile_options(test_planner_tunables)
endif()
