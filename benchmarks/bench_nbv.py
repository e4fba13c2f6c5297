"""Next-best-view benchmark: the gain of 16 candidate views on a 20k-point crate cloud (the top
view of 15 apples in world, the most exposed apple the target), the thesis's empty-pixel gain
and the rear-side gain; no reference implementation (target 20 ms)."""

import sys

import numpy as np

from fruitpack.bench import benchmark, figures, median_ms
from fruitpack.nbv import GainSettings, sphere_views, view_gains
from fruitpack.workcell import crate

sys.path.insert(0, str(__import__("pathlib").Path(__file__).resolve().parent))
from scenes import top_view_cloud  # noqa: E402


@benchmark("nbv_gain")
def nbv_gain():
    points, flags, frame, _ = top_view_cloud(20000)
    T = frame.camera_pose
    world_points = points @ T[:3, :3].T + T[:3, 3]
    lo, hi = crate().inner_bounds()
    views = np.array(
        [v.pose for v in sphere_views([(lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, hi[2]], 0.4, [30, 50], 8)]
    )
    K, w, h = frame.intrinsics.K, frame.intrinsics.width, frame.intrinsics.height
    thesis = GainSettings()
    rear = GainSettings(method="rear_side")
    ours = median_ms(lambda: view_gains(world_points, flags, views, K, w, h, thesis), 15)
    rear_ms = median_ms(lambda: view_gains(world_points, flags, views, K, w, h, rear, origin=T[:3, 3]), 15)
    print(
        f"  nbv_gain: {len(views)} views, {len(points)} points ({int(flags.sum())} on the target): empty pixels "
        f"{ours:.1f} ms, rear side {rear_ms:.1f} ms",
        file=sys.stderr,
    )
    return figures(
        ours_ms=ours,
        target_ms=20.0,
        rear_side_ms=rear_ms,
        views=len(views),
        points=len(points),
        target_points=int(flags.sum()),
    )
