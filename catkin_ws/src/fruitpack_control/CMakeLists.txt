cmake_minimum_required(VERSION 3.16)
project(fruitpack_control)

find_package(catkin REQUIRED COMPONENTS roscpp std_msgs)
find_package(fruitpack_core CONFIG REQUIRED)
# ros_control is not in Debian: build the plugin only where it is (a franka_ros machine).
# controller_interface is looked for first: Debian's pluginlib is ROS 2's (ament), whose
# CMake config fails outside an ament environment, so it is only looked for beside ROS 1's
# controller_interface.
find_package(controller_interface QUIET)
if(controller_interface_FOUND)
  find_package(hardware_interface QUIET)
  find_package(pluginlib QUIET)
  find_package(realtime_tools QUIET)
endif()

catkin_package(CATKIN_DEPENDS roscpp std_msgs)

if(controller_interface_FOUND AND hardware_interface_FOUND AND pluginlib_FOUND AND realtime_tools_FOUND)
  add_library(${PROJECT_NAME} src/guarded_velocity_controller.cpp)
  target_include_directories(${PROJECT_NAME} SYSTEM PRIVATE ${catkin_INCLUDE_DIRS} ${controller_interface_INCLUDE_DIRS}
                             ${hardware_interface_INCLUDE_DIRS} ${pluginlib_INCLUDE_DIRS} ${realtime_tools_INCLUDE_DIRS})
  target_link_libraries(${PROJECT_NAME} fruitpack::core ${catkin_LIBRARIES} ${controller_interface_LIBRARIES}
                        ${hardware_interface_LIBRARIES} ${pluginlib_LIBRARIES} ${realtime_tools_LIBRARIES})
  fruitpack_set_compile_options(${PROJECT_NAME})
  install(TARGETS ${PROJECT_NAME} LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION})
  install(FILES ${PROJECT_NAME}_plugins.xml DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
else()
  message(STATUS "${PROJECT_NAME}: controller_interface, hardware_interface, pluginlib or realtime_tools not "
                 "found: GuardedVelocityController is not built (its logic, fruitpack::VelocityCommandGuard, is "
                 "built and tested in src_cpp)")
endif()
install(DIRECTORY config DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
