"""Clouds from successive views fused in world by a voxel grid, with a bounded history (the
merge is the C++ fruitpack::CloudFusion, which the cloud_fusion node runs too)."""

from __future__ import annotations

from collections import deque

import numpy as np


def voxel_downsample(points: np.ndarray, voxel: float) -> np.ndarray:
    """One point per occupied voxel: the centroid of the points in it (non-finite rows dropped)."""
    fusion = CloudFusion(voxel, 1)
    fusion.add(points)
    return fusion.fused()[0]


class CloudFusion:
    """Keeps the last `max_clouds` clouds (world frame) and merges them on demand. Target flags
    travel with the points, so the fused cloud says which voxels hold target points."""

    def __init__(self, voxel: float = 0.005, max_clouds: int = 4, outlier_neighbours: int = 0, outlier_radius=0.015):
        """outlier_neighbours (> 0): a merged point needs this many others within outlier_radius
        (cloud_fusion's nbv.fusion_outlier_neighbours and perception.outlier_radius)."""
        if voxel <= 0 or max_clouds < 1:
            raise ValueError("voxel must be positive and max_clouds at least 1")
        self.voxel = float(voxel)
        self.outliers = (int(outlier_neighbours), float(outlier_radius))
        self.clouds = deque(maxlen=int(max_clouds))

    def __len__(self) -> int:
        return len(self.clouds)

    def add(self, points_world: np.ndarray, target: np.ndarray = None, T_world_cam: np.ndarray = None) -> None:
        """One view's cloud in world, its target flags, and the pose of the camera that took it
        (the voxel gains carve free space from it)."""
        points_world = np.asarray(points_world, float).reshape(-1, 3)
        target = np.zeros(len(points_world), bool) if target is None else np.asarray(target, bool)
        if target.shape != (len(points_world),):
            raise ValueError(f"target must be one flag per point ({len(points_world)}), not {target.shape}")
        keep = np.isfinite(points_world).all(axis=1)
        pose = None if T_world_cam is None else np.asarray(T_world_cam, float)
        self.clouds.append((points_world[keep], target[keep], pose))

    def view_clouds(self) -> list:
        """The clouds whose camera pose is known, as voxel_gain.ViewCloud."""
        from fruitpack.nbv.voxel_gain import ViewCloud

        return [ViewCloud(c[0], c[2]) for c in self.clouds if c[2] is not None]

    def clear(self) -> None:
        self.clouds.clear()

    def fused(self):
        """(points (M, 3), target (M,) bool): voxel centroids; a voxel is target when any of its
        points is."""
        if not self.clouds:
            return np.zeros((0, 3)), np.zeros(0, bool)
        from fruitpack import _core

        options = _core.CloudFusionOptions()
        options.voxel_size, options.max_views = self.voxel, len(self.clouds)
        options.outlier_neighbours, options.outlier_radius = self.outliers
        merge = _core.CloudFusion(options)
        for points, target, _ in self.clouds:
            merge.add(points, target.astype(np.uint8))
        points, labels = merge.fused()
        return points.astype(float), labels.astype(bool)
