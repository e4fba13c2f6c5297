"""Perception benchmarks: cloud registration of one 640 x 480 frame, C++ (PCL) against Open3D."""

import sys
import time

import numpy as np

from fruitpack import _core
from fruitpack.bench import benchmark, figures
from fruitpack.sim.world import SimWorld


def _frame():
    world = SimWorld.build("apple", 15, 3)
    world.settle()
    frame = world.render("top_view")  # sensor-model depth, as the node gets it
    world.close()
    return frame.depth.astype(np.float32), frame.intrinsics


def _median_ms(fn, repeats=5):
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append((time.perf_counter() - t0) * 1000)
    return float(np.median(times))


@benchmark("cloud_registration")
def cloud_registration():
    import open3d as o3d

    depth, k = _frame()
    reg = _core.CloudRegistration()
    ours_points = len(reg.process(depth, k.K)[0])
    ours = _median_ms(lambda: reg.process(depth, k.K))
    intrinsic = o3d.camera.PinholeCameraIntrinsic(k.width, k.height, k.fx, k.fy, k.cx, k.cy)
    image = o3d.geometry.Image(depth)

    def open3d_pipeline():
        cloud = o3d.geometry.PointCloud.create_from_depth_image(image, intrinsic, depth_scale=1.0, depth_trunc=3.0)
        cloud = cloud.voxel_down_sample(0.005)
        cloud, _ = cloud.remove_radius_outlier(nb_points=25, radius=0.015)
        return cloud

    ref_points = len(open3d_pipeline().points)
    reference = _median_ms(open3d_pipeline)
    print(f"  cloud_registration: ours {ours:.1f} ms ({ours_points} points), "
          f"Open3D {reference:.1f} ms ({ref_points} points)", file=sys.stderr)
    return figures(ours_ms=ours, reference="Open3D create_from_depth_image + voxel_down_sample + remove_radius_outlier",
                   reference_ms=reference, target_ratio=3.0, ours_points=ours_points, reference_points=ref_points)
