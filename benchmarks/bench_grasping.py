"""Grasping benchmarks: collision scoring of 200 candidates on a 20k-point scene cloud, the C++
scorer against the NumPy reference."""

import sys

import numpy as np

from fruitpack.bench import benchmark, figures, median_ms
from fruitpack.grasping.registry import make_generator
from fruitpack.grasping.scoring import gripper_geometry, make_scorer

sys.path.insert(0, str(__import__("pathlib").Path(__file__).resolve().parent))
from scenes import top_view_cloud  # noqa: E402
from scorer_numpy import numpy_counts  # noqa: E402


def _scene(points_wanted=20000, candidates=200):
    """A 15-apple top view: the registered cloud (subsampled to 20k points) and 200 geometric
    candidates on its most exposed apple."""
    points, flags, frame, rng = top_view_cloud(points_wanted)
    grasps = make_generator("geometric").generate(points, flags, frame.camera_pose)
    pick = rng.choice(len(grasps), size=min(candidates, len(grasps)), replace=False)
    return points.astype(np.float32), flags.astype(np.uint8), grasps.poses[pick], grasps.widths[pick]


@benchmark("collision_scoring")
def collision_scoring():
    points, flags, poses, widths = _scene()
    scorer, g = make_scorer(), gripper_geometry()
    ours_counts = scorer.score(poses, widths, points, flags)
    ref_counts = numpy_counts(g, poses, widths, points, flags)
    ours = median_ms(lambda: scorer.score(poses, widths, points, flags), 10)
    reference = median_ms(lambda: numpy_counts(g, poses, widths, points, flags), 3)
    disagree = int(np.abs(ours_counts - ref_counts).sum())
    print(
        f"  collision_scoring: {len(poses)} candidates, {len(points)} points: ours {ours:.2f} ms, NumPy "
        f"{reference:.1f} ms, counts differing by {disagree} (float32 vs float64 at box faces)",
        file=sys.stderr,
    )
    return figures(
        ours_ms=ours,
        reference="NumPy, every point against every box per candidate",
        reference_ms=reference,
        target_ratio=10.0,
        candidates=len(poses),
        points=len(points),
        count_disagreement=disagree,
    )


@benchmark("grasp_network")
def grasp_network():
    """The shipped grasp network on one local region of NUM_POINTS points (forward pass only,
    and the whole generator: region, forward, grasps on the target)."""
    import torch

    from fruitpack.grasping.network import NUM_POINTS, ContactGraspNetGenerator, local_region

    points, flags, _, _ = _scene()
    generator = ContactGraspNetGenerator()
    _, xyz, _ = local_region(points.astype(np.float64), flags.astype(bool), np.random.default_rng(0))
    x = torch.from_numpy(xyz)[None]
    with torch.no_grad():
        forward = median_ms(lambda: generator.model(x), 10)
    T = np.eye(4)
    whole = median_ms(lambda: generator.generate(points, flags.astype(bool), T), 10)
    print(
        f"  grasp_network: {NUM_POINTS} points, forward {forward:.1f} ms, generator {whole:.1f} ms "
        f"({torch.get_num_threads()} threads)",
        file=sys.stderr,
    )
    return figures(
        ours_ms=forward, generator_ms=whole, target_ms=150.0, points=NUM_POINTS, threads=torch.get_num_threads()
    )
