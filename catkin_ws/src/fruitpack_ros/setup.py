# catkin's Python setup (catkin_python_setup in CMakeLists.txt): not for pip.
from catkin_pkg.python_setup import generate_distutils_setup
from setuptools import setup

setup(**generate_distutils_setup(packages=["fruitpack_ros"], package_dir={"": "src"}))
