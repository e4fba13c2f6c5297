cmake_minimum_required(VERSION 3.16)
project(fruitpack_sim)

find_package(catkin REQUIRED COMPONENTS geometry_msgs roscpp sensor_msgs)
find_package(pybind11 CONFIG REQUIRED)
catkin_package(CATKIN_DEPENDS geometry_msgs roscpp sensor_msgs)

# The sim node's lockstep traffic (/joint_states, the stamped command) in roscpp, imported by
# sim_node as `fruitpack_sim_bridge` from the workspace's Python path.
add_library(${PROJECT_NAME}_bridge MODULE src/lockstep_bridge.cpp)
target_include_directories(${PROJECT_NAME}_bridge SYSTEM PRIVATE ${catkin_INCLUDE_DIRS})
target_link_libraries(${PROJECT_NAME}_bridge PRIVATE pybind11::module ${catkin_LIBRARIES})
target_compile_features(${PROJECT_NAME}_bridge PRIVATE cxx_std_17)
pybind11_extension(${PROJECT_NAME}_bridge)  # no "lib" prefix, the interpreter's suffix
set_target_properties(${PROJECT_NAME}_bridge PROPERTIES
  LIBRARY_OUTPUT_DIRECTORY ${CATKIN_DEVEL_PREFIX}/${CATKIN_GLOBAL_PYTHON_DESTINATION})

catkin_install_python(PROGRAMS scripts/sim_node DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
install(TARGETS ${PROJECT_NAME}_bridge LIBRARY DESTINATION ${CATKIN_GLOBAL_PYTHON_DESTINATION})
install(DIRECTORY config launch DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})

if(CATKIN_ENABLE_TESTING)
  find_package(rostest REQUIRED)
  foreach(t sim_interface sim_no_timeout sim_gripper sim_lockstep sim_reflex)
    add_rostest(test/${t}.test DEPENDENCIES ${PROJECT_NAME}_bridge)
  endforeach()
endif()
