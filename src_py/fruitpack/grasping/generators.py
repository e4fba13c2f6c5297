"""One interface for every grasp generator, chosen by name (`network`, `geometric`), as
vgn/active_grasp register their policies: generate(points, target, T_world_cam) -> GraspSet
in the cloud's (camera) frame."""

from __future__ import annotations

from typing import Callable, Dict, Optional

import numpy as np

from fruitpack.grasping.candidates import GraspSet

GENERATORS: Dict[str, Callable[..., "GraspGenerator"]] = {}


class GraspGenerator:
    name = "base"

    def generate(self, points: np.ndarray, target: np.ndarray, T_world_cam: np.ndarray,
                 image: Optional[np.ndarray] = None) -> GraspSet:
        """points (N, 3) in the camera frame, target (N,) bool: the target fruit's points."""
        raise NotImplementedError


def register(name: str):
    def wrap(cls):
        cls.name = name
        GENERATORS[name] = cls
        return cls

    return wrap


def make_generator(name: str, **kwargs) -> GraspGenerator:
    from fruitpack.grasping import geometric  # noqa: F401  (registers itself)

    try:
        from fruitpack.grasping import network  # noqa: F401
    except ImportError:
        pass
    if name not in GENERATORS:
        raise ValueError(f"unknown grasp generator '{name}'; known: {', '.join(sorted(GENERATORS))}")
    return GENERATORS[name](**kwargs)
