cmake_minimum_required(VERSION 3.16)
project(fruitpack_perception)

find_package(catkin REQUIRED COMPONENTS diagnostic_updater dynamic_reconfigure fruitpack_msgs roscpp sensor_msgs tf2_ros)
# The C++ core, built once by src_cpp and linked here (not copied).
find_package(fruitpack_core CONFIG REQUIRED)

generate_dynamic_reconfigure_options(cfg/CloudRegistration.cfg cfg/NextBestView.cfg cfg/Segmentation.cfg)
catkin_package(CATKIN_DEPENDS diagnostic_updater dynamic_reconfigure fruitpack_msgs roscpp sensor_msgs tf2_ros)

add_executable(cloud_registration_node src/cloud_registration_node.cpp)
target_include_directories(cloud_registration_node SYSTEM PRIVATE ${catkin_INCLUDE_DIRS})
target_link_libraries(cloud_registration_node fruitpack::core ${catkin_LIBRARIES})
add_dependencies(cloud_registration_node ${PROJECT_NAME}_gencfg)
fruitpack_set_compile_options(cloud_registration_node)

add_executable(cloud_fusion_node src/cloud_fusion_node.cpp)
target_include_directories(cloud_fusion_node SYSTEM PRIVATE ${catkin_INCLUDE_DIRS})
target_link_libraries(cloud_fusion_node fruitpack::core ${catkin_LIBRARIES})
add_dependencies(cloud_fusion_node ${catkin_EXPORTED_TARGETS})
fruitpack_set_compile_options(cloud_fusion_node)

install(TARGETS cloud_fusion_node cloud_registration_node RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
catkin_install_python(PROGRAMS scripts/grading_node scripts/grid_detector scripts/next_best_view scripts/segmentation_node DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
install(DIRECTORY launch DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
install(DIRECTORY rviz DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})

if(CATKIN_ENABLE_TESTING)
  find_package(rostest REQUIRED)
  find_package(roslaunch REQUIRED)
  roslaunch_add_file_check(launch)
  add_rostest(test/cloud_registration.test DEPENDENCIES cloud_registration_node)
  add_rostest(test/cloud_fusion.test DEPENDENCIES cloud_fusion_node)
  add_rostest(test/grading.test)
  add_rostest(test/grid_detector.test)
  add_rostest(test/next_best_view.test)
  add_rostest(test/segmentation.test)
endif()
