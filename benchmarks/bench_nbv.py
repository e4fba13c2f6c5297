"""Next-best-view benchmarks on one crate of 15 apples (seed 3), the most exposed apple the
target: `nbv_gain`, one step's gains over every candidate view of fruitpack.yaml (the loop's
gain is `ours_ms`, target 50 ms; every gain of fruitpack.nbv is timed beside it), and
`cloud_fusion`, three registered views (the top view and two of the candidates) merged in world
by fruitpack::CloudFusion with their target labels, against Open3D's voxel grid and radius
filter on the same points (no labels; target 30 ms)."""

import dataclasses
import sys

import numpy as np

from fruitpack import _core
from fruitpack.bench import benchmark, figures, median_ms
from fruitpack.grasping.detection import by_exposure, target_flags
from fruitpack.nbv import load_nbv_settings
from fruitpack.nbv.gain import METHODS
from fruitpack.nbv.planner import NextBestViewPlanner

sys.path.insert(0, str(__import__("pathlib").Path(__file__).resolve().parent))
from scenes import top_view_cloud  # noqa: E402


@benchmark("nbv_gain")
def nbv_gain():
    points, flags, frame, _ = top_view_cloud(20000)
    settings = load_nbv_settings()
    views = settings.views()
    K, w, h = frame.intrinsics.K, frame.intrinsics.width, frame.intrinsics.height
    planner = NextBestViewPlanner(settings, views)
    instances = frame.instances
    planner.add_view(points, frame.camera_pose, K, instances, by_exposure(instances)[0])
    per_gain = {}
    for method in METHODS:
        planner.settings = dataclasses.replace(settings, gain=dataclasses.replace(settings.gain, method=method))
        per_gain[method] = median_ms(lambda: planner.choose(w, h, [settings.initial_view]), 9)
    ours = per_gain[settings.gain.method]
    print(
        f"  nbv_gain: {len(views)} candidate views, {len(points)} points ({int(flags.sum())} on the target): "
        + ", ".join(f"{m} {t:.1f} ms" for m, t in per_gain.items()),
        file=sys.stderr,
    )
    return figures(
        ours_ms=ours,
        target_ms=50.0,
        gain=settings.gain.method,
        views=len(views),
        **{f"{m}_ms": t for m, t in per_gain.items()},
    )


def _three_views():
    """(world points, target flags) of three registered views of one scene."""
    from fruitpack.sim.world import SimWorld

    world = SimWorld.build("apple", 15, 3)
    world.settle()
    settings = load_nbv_settings()
    candidates = {v.name: v.pose for v in settings.views()}
    clouds = []
    target = None
    for name in (settings.initial_view, "sphere_p30_a0", "sphere_p45_a4"):
        if name != settings.initial_view:
            eye = candidates[name][:3, 3]
            world.set_view_camera(eye, eye + candidates[name][:3, 2], "top_view")
        frame = world.render("top_view", rng=np.random.default_rng(1))
        pts, _ = _core.CloudRegistration().process(frame.depth, frame.intrinsics.K)
        target = target if target is not None else by_exposure(frame.instances)[0]
        flags = target_flags(pts, frame.instances == target, frame.intrinsics.K)
        T = frame.camera_pose
        clouds.append((pts @ T[:3, :3].T + T[:3, 3], flags))
    world.close()
    return clouds


@benchmark("cloud_fusion")
def cloud_fusion():
    import open3d as o3d

    clouds = _three_views()
    settings = load_nbv_settings()
    options = _core.CloudFusionOptions()
    options.voxel_size = settings.fusion_voxel
    options.outlier_neighbours = 5
    options.outlier_radius = 0.015
    labelled = [(p.astype(np.float32), f.astype(np.uint8)) for p, f in clouds]

    def ours_fuse():
        fusion = _core.CloudFusion(options)
        for p, f in labelled:
            fusion.add(p, f)
        return fusion.fused()

    merged, labels = ours_fuse()
    ours = median_ms(ours_fuse, 9)

    def open3d_fuse():
        cloud = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(np.vstack([p for p, _ in clouds])))
        down = cloud.voxel_down_sample(options.voxel_size)
        return down.remove_radius_outlier(options.outlier_neighbours, options.outlier_radius)[0]

    ref = median_ms(open3d_fuse, 9)
    n_in = sum(len(p) for p, _ in clouds)
    print(
        f"  cloud_fusion: 3 views, {n_in} points -> {len(merged)} ({int(labels.sum())} on the target): "
        f"ours {ours:.1f} ms, Open3D {ref:.1f} ms",
        file=sys.stderr,
    )
    return figures(
        ours_ms=ours,
        reference="open3d voxel_down_sample + remove_radius_outlier",
        reference_ms=ref,
        target_ms=30.0,
        points_in=n_in,
        points_out=len(merged),
        target_points=int(labels.sum()),
    )
