"""The robot: parameters, URDF generation and a reference DH kinematics."""

from fruitpack.robot.params import GripperParams, RobotParams, load_gripper_params, load_robot_params

__all__ = ["GripperParams", "RobotParams", "load_gripper_params", "load_robot_params"]
