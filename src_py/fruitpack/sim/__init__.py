"""MuJoCo simulation of the workcell: Panda with soft fingers, wrist camera, crate of fruit, tray.

ROS-free; the sim node in ``fruitpack_sim`` wraps it behind the robot's ROS interface.
"""

GENERATOR_VERSION = 1
