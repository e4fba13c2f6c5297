"""The interface every grasp generator implements: generate(points, target, T_world_cam) ->
GraspSet in the cloud's (camera) frame. The generators by name: fruitpack.grasping.registry."""

from __future__ import annotations

import numpy as np

from fruitpack.grasping.candidates import GraspSet


class GraspGenerator:
    name = "base"

    def generate(
        self, points: np.ndarray, target: np.ndarray, T_world_cam: np.ndarray, image: np.ndarray | None = None
    ) -> GraspSet:
        """points (N, 3) in the camera frame, target (N,) bool: the target fruit's points."""
        raise NotImplementedError
