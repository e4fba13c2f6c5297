"""A held fruit's views for the grading (the loop's inspection, issue 33), ROS-free: the wrist
camera's frame its grasp was decided on and one trigger of the inspection cameras, each with the
hand's rotation then (the skin map is kept in the hand's frame: the fruit turns with it). What
the grading node checks and builds from a request before it runs the detector."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from fruitpack.grading.detector import View

MAX_RADIUS = 0.08  # m: half of the widest opening (franka_gripper 80 mm): a larger one is no fruit held


@dataclass(frozen=True)
class CameraFrame:
    """One colour frame and where its camera was: RGB (H, W, 3) uint8, K 3x3, the optical frame in world."""

    rgb: np.ndarray
    K: np.ndarray
    T_world_cam: np.ndarray


def _pose_problem(T: np.ndarray, what: str) -> str | None:
    T = np.asarray(T, float)
    if T.shape != (4, 4) or not np.all(np.isfinite(T)):
        return f"{what} is not a finite pose"
    R = T[:3, :3]
    if not np.allclose(R.T @ R, np.eye(3), atol=1e-3) or np.linalg.det(R) < 0.0:
        return f"{what} has no rotation (a quaternion of zero length?)"
    return None


def _frame_problem(f: CameraFrame, what: str) -> str | None:
    K = np.asarray(f.K, float)
    if f.rgb.ndim != 3 or f.rgb.shape[2] != 3 or f.rgb.size == 0:
        return f"{what}: not a colour image"
    if K.shape != (3, 3) or not np.all(np.isfinite(K)) or K[0, 0] <= 0 or K[1, 1] <= 0:
        return f"{what}: camera_info K is not a camera's"
    return _pose_problem(f.T_world_cam, f"{what}'s camera")


def centre_from_cloud(
    points_cam: np.ndarray, K: np.ndarray, instances: np.ndarray, target: int, radius: float, T_world_cam: np.ndarray
) -> np.ndarray | None:
    """The fruit's centre in world from the cloud's points that project into its instance mask:
    their centroid pushed back along the view by 2r/3 (the projected cap's centroid lies that far
    in front of a sphere's centre; sim.inspection.centre_from_depth, the evaluation's, likewise).
    None for fewer than 20 such points."""
    p = np.asarray(points_cam, float)
    p = p[np.isfinite(p).all(axis=1) & (p[:, 2] > 1e-3)]
    if len(p) == 0:
        return None
    K = np.asarray(K, float)
    u = np.round(K[0, 0] * p[:, 0] / p[:, 2] + K[0, 2]).astype(int)
    v = np.round(K[1, 1] * p[:, 1] / p[:, 2] + K[1, 2]).astype(int)
    h, w = instances.shape
    inside = (u >= 0) & (u < w) & (v >= 0) & (v < h)
    mine = np.zeros(len(p), bool)
    mine[inside] = instances[v[inside], u[inside]] == target
    if mine.sum() < 20:
        return None
    c = p[mine].mean(axis=0)
    c = c + (2.0 / 3.0) * radius * c / np.linalg.norm(c)
    T = np.asarray(T_world_cam, float)
    return T[:3, :3] @ c + T[:3, 3]


def held_fruit_views(
    crate: CameraFrame | None,
    crate_centre: Sequence[float] | None,
    T_grasp: np.ndarray,
    station: Sequence[CameraFrame],
    T_hold: np.ndarray,
    radius: float,
) -> tuple[list[View] | None, str]:
    """(views, "") for DefectDetector.grade, or (None, why) for a request that cannot be graded.
    The crate view's fruit centre is as that frame showed it (None: no crate view), its hand
    rotation the grasp's; the station views' centre and rotation are the TCP's at the station
    (the grasp holds the fruit's centre between the fingers, at the TCP)."""
    if not np.isfinite(radius) or not 0.0 < radius <= MAX_RADIUS:
        return None, f"radius {radius!r} m is no held fruit's (0 to {MAX_RADIUS} m)"
    if not station:
        return None, "no inspection camera frame"
    for T, what in ((T_hold, "the hold pose"), (T_grasp, "the grasp pose")):
        problem = _pose_problem(T, what)
        if problem:
            return None, problem
    views = []
    if crate is not None:
        centre = None if crate_centre is None else np.asarray(crate_centre, float)
        if centre is None or centre.shape != (3,) or not np.all(np.isfinite(centre)):
            return None, "the crate view's fruit centre is not a finite point"
        problem = _frame_problem(crate, "the crate view")
        if problem:
            return None, problem
        views.append(
            View(crate.rgb, np.asarray(crate.K, float), np.asarray(crate.T_world_cam, float), centre, T_grasp[:3, :3])
        )
    T_hold = np.asarray(T_hold, float)
    for k, f in enumerate(station):
        problem = _frame_problem(f, f"inspection camera {k}")
        if problem:
            return None, problem
        views.append(
            View(f.rgb, np.asarray(f.K, float), np.asarray(f.T_world_cam, float), T_hold[:3, 3].copy(), T_hold[:3, :3])
        )
    return views, ""
