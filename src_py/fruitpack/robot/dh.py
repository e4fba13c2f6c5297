"""Forward kinematics straight from the modified DH table (Craig), independent of the URDF.

This is the reference the URDF/KDL kinematics are tested against; the product computes
kinematics in C++ from the URDF (``fruitpack._core``).
"""

from __future__ import annotations

import numpy as np

from fruitpack.robot.params import GripperParams, RobotParams
from fruitpack.robot.transforms import homogeneous, rot_x, rot_z


def craig_transform(a: float, d: float, alpha: float, theta: float) -> np.ndarray:
    """RotX(alpha) TransX(a) RotZ(theta) TransZ(d)."""
    ca, sa = np.cos(alpha), np.sin(alpha)
    ct, st = np.cos(theta), np.sin(theta)
    return np.array(
        [[ct, -st, 0.0, a], [st * ca, ct * ca, -sa, -d * sa], [st * sa, ct * sa, ca, d * ca], [0.0, 0.0, 0.0, 1.0]]
    )


def flange_pose(q, robot: RobotParams) -> np.ndarray:
    """Pose of panda_link8 (the flange) in panda_link0."""
    q = np.asarray(q, dtype=float)
    if q.shape != (robot.dof,):
        raise ValueError(f"expected {robot.dof} joint values, got shape {q.shape}")
    T = np.eye(4)
    for (a, d, alpha), theta in zip(robot.dh_modified, q):
        T = T @ craig_transform(a, d, alpha, theta)
    a, d, alpha = robot.flange
    return T @ craig_transform(a, d, alpha, 0.0)


def tcp_pose(q, robot: RobotParams, gripper: GripperParams) -> np.ndarray:
    """Pose of panda_hand_tcp in panda_link0."""
    hand = homogeneous(rot_z(robot.hand_yaw_on_flange), [0.0, 0.0, 0.0])
    tcp = homogeneous(np.eye(3), [0.0, 0.0, gripper.tcp_z])
    return flange_pose(q, robot) @ hand @ tcp


def joint_origin(a: float, d: float, alpha: float):
    """The URDF <origin> (xyz, rpy) equivalent to one modified DH row at q = 0."""
    xyz = np.array([a, 0.0, 0.0]) + rot_x(alpha) @ np.array([0.0, 0.0, d])
    return xyz, (alpha, 0.0, 0.0)
