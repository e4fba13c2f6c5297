cmake_minimum_required(VERSION 3.16)
project(fruitpack_hardware)

find_package(catkin REQUIRED)
catkin_package()

install(DIRECTORY launch DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
# hw.launch is not file-checked at build time: its includes need the drivers, which only a lab's
# machines have. tests/test_hw_launch.py checks it against stand-in packages of the same names.
