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
    """The shipped grasp network on one local region of NUM_POINTS points: ONNX Runtime on the
    C++ core's sampling (the runtime), torch on the same indices, torch with its own sampling
    (training's path)."""
    import torch

    from fruitpack.grasping.network_generator import ContactGraspNetGenerator
    from fruitpack.grasping.network_sampling import INDEX_INPUTS, NUM_POINTS, local_region, sample

    points, flags, _, _ = _scene()
    onnx, eager = ContactGraspNetGenerator(), ContactGraspNetGenerator(backend="torch")
    _, xyz, _ = local_region(points.astype(np.float64), flags.astype(bool), np.random.default_rng(0))
    x = xyz[None]
    sampling = median_ms(lambda: sample(x), 10)
    idx = sample(x)
    ours = median_ms(lambda: onnx.net(x, sample(x)), 10)
    model, tx = eager.net.model, torch.from_numpy(x)
    with torch.no_grad():
        torch_same = median_ms(lambda: model.forward_sampled(tx, *(torch.from_numpy(idx[k]) for k in INDEX_INPUTS)), 5)
        torch_own = median_ms(lambda: model(tx), 3)
    print(
        f"  grasp_network: {NUM_POINTS} points: ONNX Runtime {ours:.1f} ms (C++ sampling {sampling:.1f} of them), "
        f"torch {torch_same:.1f} ms on the same indices, {torch_own:.1f} ms with its own sampling "
        f"({torch.get_num_threads()} threads)",
        file=sys.stderr,
    )
    return figures(
        ours_ms=ours,
        sampling_ms=sampling,
        reference="torch on the same indices",
        reference_ms=torch_same,
        torch_own_sampling_ms=torch_own,
        points=NUM_POINTS,
        threads=torch.get_num_threads(),
    )


@benchmark("grasp_detection")
def grasp_detection():
    """The whole detection the grasp service runs, segmented cloud to selected grasp: the top
    view of 15 apples (its registered cloud, the sim's instances), the 6 most exposed as
    targets (fruitpack.yaml target_candidates), the network generator batched over them, every
    candidate scored for collisions and selected. ONNX Runtime (the runtime) beside torch."""
    from fruitpack.grasping.detection import detector_from_config
    from fruitpack.grasping.network_generator import ContactGraspNetGenerator

    points, _, frame, _ = top_view_cloud(10**9)
    detector = detector_from_config("network")
    K, T = frame.intrinsics.K, frame.camera_pose

    def run():
        det = detector.detect(points, K, frame.instances, 0, T)
        assert det.success, det.message
        return det

    det = run()
    ours = median_ms(run, 5)
    detector.generator = ContactGraspNetGenerator(backend="torch")
    torch_ms = median_ms(run, 3)
    detector.generator = detector_from_config("geometric").generator
    geometric = median_ms(run, 3)
    targets = detector.settings.target_candidates
    print(
        f"  grasp_detection: {len(points)} points, up to {targets} targets: ONNX Runtime {ours:.0f} ms, torch "
        f"{torch_ms:.0f} ms, geometric {geometric:.0f} ms ({det.candidates} network candidates)",
        file=sys.stderr,
    )
    return figures(
        ours_ms=ours,
        target_ms=150.0,
        reference="the same detection with the network in torch",
        reference_ms=torch_ms,
        geometric_ms=geometric,
        points=len(points),
        targets=targets,
        candidates=det.candidates,
    )
