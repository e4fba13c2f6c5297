"""NextBestViewPlanner: what the next_best_view node does, without ROS. Clouds from successive
views are fused in world; on request the target is found in the fused cloud through the latest
view's mask, every candidate view's gain is computed and one is chosen (fruitpack.nbv.policy)."""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from fruitpack.grasping.detection import target_flags
from fruitpack.nbv.fusion import CloudFusion
from fruitpack.nbv.gain import SHAPE_METHODS, VOXEL_METHODS, view_gains
from fruitpack.nbv.policy import choose_view
from fruitpack.nbv.settings import NbvSettings
from fruitpack.nbv.shape_gain import shape_gains
from fruitpack.nbv.views import CandidateView
from fruitpack.nbv.voxel_gain import voxel_gains

TARGET_DEPTH_MARGIN = 0.01  # m, beyond the target's own depth extent (see target_in_view)


@dataclass
class NbvResult:
    view: CandidateView | None  # None: every candidate has been visited
    reason: str
    names: list[str]
    gains: np.ndarray  # one per candidate, zeros when no target was detected
    fused_points: int
    target_points: int
    latency_ms: float  # the gains and the choice
    list_view: str | None = None  # the view the predefined order would have taken
    policy: str = "gain"


def target_in_view(
    points_world: np.ndarray, T_world_cam: np.ndarray, K: np.ndarray, mask: np.ndarray, seen_depths: np.ndarray
) -> np.ndarray:
    """Fused points that belong to the target the latest view's mask shows: in front of that
    camera, projecting into the mask, and no deeper than the target's seen points by more than
    their own depth extent (the hidden back of a round fruit is about as deep behind its
    silhouette as its front is before it; the floor or fruit further behind are not taken)."""
    if len(points_world) == 0 or len(seen_depths) == 0:
        return np.zeros(len(points_world), bool)
    T = np.linalg.inv(T_world_cam)
    pc = points_world @ T[:3, :3].T + T[:3, 3]
    flags = target_flags(pc, mask, K)
    z = pc[:, 2]
    extent = float(seen_depths.max() - seen_depths.min())
    return flags & (z <= seen_depths.max() + extent + TARGET_DEPTH_MARGIN)


class NextBestViewPlanner:
    def __init__(self, settings: NbvSettings, views: Sequence[CandidateView]):
        if not views:
            raise ValueError("no candidate views")
        self.settings = settings
        self.views = list(views)
        self.fusion = CloudFusion(settings.fusion_voxel, settings.fusion_history)
        self._last = None  # (T_world_cam, K, mask, target depths) of the latest view with a target
        self.rng = np.random.default_rng(settings.random_seed)  # policy random's

    def reset(self) -> None:
        self.fusion.clear()
        self._last = None

    def add_view(
        self,
        points_cam: np.ndarray,
        T_world_cam: np.ndarray,
        K: np.ndarray,
        instances: np.ndarray | None,
        target_id: int,
    ) -> None:
        """One view's cloud (its camera frame), the camera's pose in world, and its instance
        image with the target's id (0: no target detected)."""
        points_cam = np.asarray(points_cam, float).reshape(-1, 3)
        points_cam = points_cam[np.isfinite(points_cam).all(axis=1)]
        T_world_cam = np.asarray(T_world_cam, float)
        world = points_cam @ T_world_cam[:3, :3].T + T_world_cam[:3, 3]
        self.fusion.add(world, T_world_cam=T_world_cam)
        self._last = None
        if target_id and instances is not None:
            mask = np.asarray(instances) == target_id
            own = target_flags(points_cam, mask, K)
            if own.any():
                self._last = (T_world_cam, np.asarray(K, float), mask, points_cam[own, 2])

    def choose(self, width: int, height: int, visited: Sequence[str]) -> NbvResult:
        """The next view from the fused cloud by the settings' policy; `width`, `height` with the
        K of add_view. Every policy but `top` computes the candidates' gains, for the record."""
        names = [v.name for v in self.views]
        points, _ = self.fusion.fused()
        policy = self.settings.policy
        t0 = time.perf_counter()
        gains, n_target = np.zeros(len(names)), 0
        if self._last is not None and policy != "top":
            T, K, mask, depths = self._last
            target = target_in_view(points, T, K, mask, depths)
            n_target = int(target.sum())
            gains = self.gains(points, target, width, height)
        detected = self._last is not None
        choice = choose_view(names, gains if detected else None, self.settings.min_gain, visited, policy, self.rng)
        latency = (time.perf_counter() - t0) * 1e3
        view = None if choice.index is None else self.views[choice.index]
        list_view = None if choice.list_index is None else names[choice.list_index]
        return NbvResult(view, choice.reason, names, gains, len(points), n_target, latency, list_view, policy)

    def gains(self, points: np.ndarray, target: np.ndarray, width: int, height: int) -> np.ndarray:
        """Every candidate's gain for the target (flags over the fused `points`)."""
        T, K = self._last[0], self._last[1]
        poses = np.array([v.pose for v in self.views])
        g = self.settings.gain
        if g.method in VOXEL_METHODS:
            return voxel_gains(self.fusion.view_clouds(), points[target], poses, K, width, height, g).gains
        if g.method in SHAPE_METHODS:
            return shape_gains(points, target, poses, K, width, height, g).gains
        return view_gains(points, target, poses, K, width, height, g, origin=T[:3, 3]).gains
