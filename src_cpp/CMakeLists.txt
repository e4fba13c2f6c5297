cmake_minimum_required(VERSION 3.16)
project(fruitpack_core VERSION 0.1.0 LANGUAGES CXX)

# The ROS-free C++ core: kinematics (KDL from the URDF) and, in later parts, cloud filtering,
# collision scoring, iLQR and the controller law. Built once; the catkin nodes link it through
# the exported CMake package `fruitpack_core`, Python imports it as `fruitpack._core`.

list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/../cmake")
include(FruitpackCompileOptions)

if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

option(FRUITPACK_BUILD_TESTS "Build the gtest unit tests" ON)
option(FRUITPACK_BUILD_PYTHON "Build the pybind11 module fruitpack._core" ON)
set(FRUITPACK_PYTHON_MODULE_DIR "${CMAKE_CURRENT_SOURCE_DIR}/../src_py/fruitpack"
    CACHE PATH "Where the pybind11 module is placed (in place, beside the Python package)")

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(orocos_kdl REQUIRED)
find_package(kdl_parser REQUIRED)
find_package(PCL 1.10 REQUIRED COMPONENTS common filters kdtree search)

add_library(fruitpack_core SHARED
  src/robot_kinematics.cpp
  src/ilqr_planner.cpp
  src/inverse_kinematics.cpp
  src/arm_collision.cpp
  src/motion_planner.cpp
  src/joint_velocity_controller.cpp
  src/velocity_command_guard.cpp
  src/contact_guard.cpp
  src/workcell.cpp
  src/cloud_registration.cpp
  src/cloud_fusion.cpp
  src/gripper_collision.cpp
  src/point_sampling.cpp
  src/path_retimer.cpp
)
add_library(fruitpack::core ALIAS fruitpack_core)
set_target_properties(fruitpack_core PROPERTIES EXPORT_NAME core)
target_include_directories(fruitpack_core PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:include>)
# kdl_parser is a catkin-generated config (variables, no targets).
target_include_directories(fruitpack_core SYSTEM PRIVATE ${kdl_parser_INCLUDE_DIRS})
target_include_directories(fruitpack_core SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
target_link_libraries(fruitpack_core PUBLIC Eigen3::Eigen orocos-kdl PRIVATE ${kdl_parser_LIBRARIES} ${PCL_LIBRARIES})
fruitpack_set_compile_options(fruitpack_core)

if(FRUITPACK_BUILD_PYTHON)
  find_package(Python3 REQUIRED COMPONENTS Interpreter Development.Module)
  find_package(pybind11 CONFIG REQUIRED)
  pybind11_add_module(fruitpack_core_python python/module.cpp)
  set_target_properties(fruitpack_core_python PROPERTIES
    OUTPUT_NAME _core
    LIBRARY_OUTPUT_DIRECTORY "${FRUITPACK_PYTHON_MODULE_DIR}"
    BUILD_RPATH "$<TARGET_FILE_DIR:fruitpack_core>")
  target_link_libraries(fruitpack_core_python PRIVATE fruitpack_core)
  fruitpack_set_compile_options(fruitpack_core_python)
endif()

if(FRUITPACK_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_executable(fruitpack_core_tests
    tests/test_robot_kinematics.cpp
    tests/test_ilqr_planner.cpp
    tests/test_joint_velocity_controller.cpp
    tests/test_velocity_command_guard.cpp
    tests/test_contact_guard.cpp
    tests/test_cloud_registration.cpp
    tests/test_cloud_fusion.cpp
    tests/test_gripper_collision.cpp
    tests/test_point_sampling.cpp
    tests/test_path_retimer.cpp
  )
  target_include_directories(fruitpack_core_tests SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
  target_link_libraries(fruitpack_core_tests PRIVATE fruitpack_core GTest::gtest_main ${PCL_LIBRARIES})
  target_compile_definitions(fruitpack_core_tests PRIVATE
    FRUITPACK_URDF_PATH="${CMAKE_CURRENT_SOURCE_DIR}/../catkin_ws/src/fruitpack_description/urdf/panda.urdf")
  fruitpack_set_compile_options(fruitpack_core_tests)
  include(GoogleTest)
  gtest_discover_tests(fruitpack_core_tests)
endif()

# Benchmark drivers (run by `make bench`).
add_executable(controller_loop_bench bench/controller_loop_bench.cpp)
target_link_libraries(controller_loop_bench PRIVATE fruitpack_core)
fruitpack_set_compile_options(controller_loop_bench)

# Export for the catkin packages: find_package(fruitpack_core CONFIG) with this build tree's
# install prefix on CMAKE_PREFIX_PATH (make setup does this).
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
install(TARGETS fruitpack_core EXPORT fruitpack_coreTargets
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(EXPORT fruitpack_coreTargets NAMESPACE fruitpack:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/fruitpack_core)
configure_package_config_file(cmake/fruitpack_coreConfig.cmake.in
  "${CMAKE_CURRENT_BINARY_DIR}/fruitpack_coreConfig.cmake"
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/fruitpack_core)
write_basic_package_version_file("${CMAKE_CURRENT_BINARY_DIR}/fruitpack_coreConfigVersion.cmake"
  COMPATIBILITY SameMajorVersion)
install(FILES
  "${CMAKE_CURRENT_BINARY_DIR}/fruitpack_coreConfig.cmake"
  "${CMAKE_CURRENT_BINARY_DIR}/fruitpack_coreConfigVersion.cmake"
  "${CMAKE_CURRENT_SOURCE_DIR}/../cmake/FruitpackCompileOptions.cmake"
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/fruitpack_core)
