"""Candidate camera views for next-best-view: the configured initial view first, then a
half-sphere of views looking at the crate (like active_grasp's), in a fixed order."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from fruitpack.robot.transforms import look_at_matrix
from fruitpack.workcell import crate, view_pose


@dataclass(frozen=True)
class CandidateView:
    name: str
    pose: np.ndarray  # 4x4 pose in world of the camera's optical frame


def sphere_views(
    center, radius: float, polar_deg: Sequence[float], azimuths: int, azimuth_offset_deg: float = 0.0
) -> list[CandidateView]:
    """Views on a half-sphere about `center`, each looking at it: for every polar angle (from
    the vertical, ascending), `azimuths` views evenly spaced about the vertical, starting at
    the robot's side (world -x from the centre) plus the offset, counter-clockwise seen from above."""
    if radius <= 0 or azimuths < 1:
        raise ValueError("radius must be positive and azimuths at least 1")
    center = np.asarray(center, float)
    views = []
    for polar in polar_deg:
        if not 0.0 <= polar < 90.0:
            raise ValueError(f"polar angle {polar} deg is not in [0, 90): the view would look up")
        th = np.radians(polar)
        for k in range(azimuths if polar > 0 else 1):
            phi = np.pi + np.radians(azimuth_offset_deg) + 2.0 * np.pi * k / azimuths
            eye = center + radius * np.array([np.sin(th) * np.cos(phi), np.sin(th) * np.sin(phi), np.cos(th)])
            T = np.eye(4)
            T[:3, :3] = look_at_matrix(eye, center)
            T[:3, 3] = eye
            views.append(CandidateView(f"sphere_p{polar:g}_a{k}", T))
    return views


def candidate_views(nbv_config: dict, initial_view: str) -> list[CandidateView]:
    """The initial view (a named view of workcell.yaml) and the half-sphere of `nbv_config`
    (fruitpack.yaml's `nbv.candidates`) about the crate's centre at its rim."""
    c = nbv_config["candidates"]
    cr = crate()
    lo, hi = cr.inner_bounds()
    center = np.array([(lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, hi[2] + float(c.get("center_height", 0.0))])
    views = [CandidateView(initial_view, view_pose(initial_view))]
    views += sphere_views(
        center,
        float(c["radius"]),
        [float(p) for p in c["polar_deg"]],
        int(c["azimuths"]),
        float(c.get("azimuth_offset_deg", 0.0)),
    )
    return views


def feasible_views(views: Sequence[CandidateView], is_reachable: Callable[[np.ndarray], bool]) -> list[CandidateView]:
    """The views the arm can reach (`is_reachable(camera pose)`, e.g. the planner's viewpoint
    plan from the ready pose), order kept."""
    return [v for v in views if is_reachable(v.pose)]


def reachable_views(settings) -> list[CandidateView]:
    """The candidate views of `settings` (an NbvSettings) the arm reaches from its ready pose
    (the planner's viewpoint plan)."""
    from fruitpack.motion import make_motion_planner
    from fruitpack.robot import load_robot_params

    planner, q0 = make_motion_planner(), load_robot_params().ready_pose
    return feasible_views(settings.views(), lambda T: bool(planner.viewpoint(q0, T)["feasible"]))
