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

    def generate_many(
        self, points: np.ndarray, targets, T_world_cam: np.ndarray, image: np.ndarray | None = None
    ) -> list[GraspSet]:
        """generate for several targets of one cloud, in order; a generator that batches
        (the network) does them in one pass."""
        return [self.generate(points, t, T_world_cam, image) for t in targets]
