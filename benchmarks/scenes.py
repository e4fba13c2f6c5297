"""The scene the grasping and next-best-view benchmarks share: 15 apples (seed 3), settled, seen
from the top view, its registered cloud subsampled, the most exposed apple the target."""

import numpy as np

from fruitpack import _core
from fruitpack.grasping.detection import by_exposure, target_flags
from fruitpack.sim.world import SimWorld


def top_view_cloud(points_wanted=20000):
    """(points in the camera frame, target flags, the frame, the subsampling's generator)."""
    world = SimWorld.build("apple", 15, 3)
    world.settle()
    frame = world.render("top_view")
    world.close()
    points, _ = _core.CloudRegistration().process(frame.depth, frame.intrinsics.K)
    rng = np.random.default_rng(0)
    points = points[rng.choice(len(points), size=min(points_wanted, len(points)), replace=False)]
    flags = target_flags(points, frame.instances == by_exposure(frame.instances)[0], frame.intrinsics.K)
    return points, flags, frame, rng
