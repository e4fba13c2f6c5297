# catkin's Python setup (catkin_python_setup in CMakeLists.txt): not for pip.
from setuptools import setup
from catkin_pkg.python_setup import generate_distutils_setup

setup(**generate_distutils_setup(packages=["fruitpack_ros"], package_dir={"": "src"}))
