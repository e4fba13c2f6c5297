"""fruitpack: bulk fruit picking and tray packing with a Franka Panda and a wrist RGB-D camera.

The package is ROS-free; ROS nodes in ``catkin_ws/src`` convert messages and call it.
"""

__version__ = "0.1.0"
