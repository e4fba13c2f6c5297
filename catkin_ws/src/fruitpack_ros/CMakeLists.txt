cmake_minimum_required(VERSION 3.16)
project(fruitpack_ros)

find_package(catkin REQUIRED)
catkin_python_setup()
catkin_package()
