"""Damped least-squares inverse kinematics on the C++ core's kinematics: for set-up poses
(tests, scene views) where a plan is not needed. The planner (iLQR) is the product's path."""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation


def pose_error(T_current: np.ndarray, T_target: np.ndarray) -> np.ndarray:
    """6-vector (position error, rotation error as a rotation vector), both in the base frame."""
    dp = T_target[:3, 3] - T_current[:3, 3]
    rotvec = Rotation.from_matrix(T_target[:3, :3] @ T_current[:3, :3].T).as_rotvec()
    return np.concatenate([dp, rotvec])


def solve_ik(
    kinematics,
    T_target: np.ndarray,
    q0: np.ndarray,
    iterations: int = 300,
    damping: float = 1e-2,
    tol_pos: float = 1e-4,
    tol_rot: float = 1e-3,
    margin: float = 0.02,
) -> tuple[np.ndarray, bool]:
    """q near q0 with kinematics.forward(q) ~ T_target, inside the joint limits less margin.
    Returns (q, converged)."""
    lo = np.asarray(kinematics.lower_limits) + margin
    hi = np.asarray(kinematics.upper_limits) - margin
    q = np.clip(np.asarray(q0, dtype=float).copy(), lo, hi)
    for _ in range(iterations):
        e = pose_error(kinematics.forward(q), T_target)
        if np.linalg.norm(e[:3]) < tol_pos and np.linalg.norm(e[3:]) < tol_rot:
            return q, True
        J = kinematics.jacobian(q)
        dq = J.T @ np.linalg.solve(J @ J.T + damping**2 * np.eye(6), e)
        step = np.linalg.norm(dq)
        if step > 0.3:
            dq *= 0.3 / step
        q = np.clip(q + dq, lo, hi)
    return q, False


def resolved_rate(
    kinematics, q: np.ndarray, twist: np.ndarray, damping: float = 1e-3, limits: np.ndarray | None = None
) -> np.ndarray:
    """Joint velocities giving the TCP this twist (linear; angular, base frame)."""
    J = kinematics.jacobian(q)
    dq = J.T @ np.linalg.solve(J @ J.T + damping**2 * np.eye(6), np.asarray(twist, dtype=float))
    if limits is not None:
        scale = np.max(np.abs(dq) / np.asarray(limits))
        if scale > 1.0:
            dq /= scale
    return dq


def top_down_grasp_pose(position, closing_axis=(1.0, 0.0, 0.0)) -> np.ndarray:
    """TCP pose at `position` approaching straight down, fingers closing along closing_axis
    (horizontal). SPEC grasp convention: +z approach, +y closing, x = y cross z."""
    z = np.array([0.0, 0.0, -1.0])
    y = np.asarray(closing_axis, dtype=float)
    y = y - y.dot(z) * z
    y /= np.linalg.norm(y)
    T = np.eye(4)
    T[:3, :3] = np.column_stack([np.cross(y, z), y, z])
    T[:3, 3] = position
    return T
