"""Perception benchmarks: cloud registration of one 640 x 480 frame, C++ (PCL) against Open3D;
segmentation through ONNX Runtime against the PyTorch model."""

import sys

import numpy as np

from fruitpack import _core
from fruitpack.bench import benchmark, figures, median_ms
from fruitpack.sim.world import SimWorld


def _frame():
    world = SimWorld.build("apple", 15, 3)
    world.settle()
    frame = world.render("top_view")  # sensor-model depth, as the node gets it
    world.close()
    return frame.depth.astype(np.float32), frame.intrinsics


@benchmark("cloud_registration")
def cloud_registration():
    import open3d as o3d

    depth, k = _frame()
    reg = _core.CloudRegistration()
    ours_points = len(reg.process(depth, k.K)[0])
    ours = median_ms(lambda: reg.process(depth, k.K))
    intrinsic = o3d.camera.PinholeCameraIntrinsic(k.width, k.height, k.fx, k.fy, k.cx, k.cy)
    image = o3d.geometry.Image(depth)

    def open3d_pipeline():
        cloud = o3d.geometry.PointCloud.create_from_depth_image(image, intrinsic, depth_scale=1.0, depth_trunc=3.0)
        cloud = cloud.voxel_down_sample(0.005)
        cloud, _ = cloud.remove_radius_outlier(nb_points=25, radius=0.015)
        return cloud

    ref_points = len(open3d_pipeline().points)
    reference = median_ms(open3d_pipeline)
    print(
        f"  cloud_registration: ours {ours:.1f} ms ({ours_points} points), "
        f"Open3D {reference:.1f} ms ({ref_points} points)",
        file=sys.stderr,
    )
    return figures(
        ours_ms=ours,
        reference="Open3D create_from_depth_image + voxel_down_sample + remove_radius_outlier",
        reference_ms=reference,
        target_ratio=3.0,
        ours_points=ours_points,
        reference_points=ref_points,
    )


@benchmark("segmentation")
def segmentation():
    """ONNX Runtime against the PyTorch model (ultralytics, in the training venv), network
    forward on the same 1 x 3 x S x S input, at the model's size and at 640."""
    import json
    import os
    import subprocess

    import onnxruntime as ort

    from fruitpack import paths
    from fruitpack.training.yolo import ensure_train_venv
    from fruitpack.vision.segmentation import make_segmenter

    segmenter = make_segmenter("onnx")
    model_size = segmenter.input_size
    sizes = sorted({model_size, 640})
    work = paths.REPO_ROOT / "build" / "bench"
    cmd = [
        str(ensure_train_venv()),
        str(paths.REPO_ROOT / "benchmarks" / "torch_seg_latency.py"),
        "--model",
        str(paths.MODELS_DIR / "fruit_seg.pt"),
        "--sizes",
        *map(str, sizes),
        "--export-dir",
        str(work),
    ]
    env = dict(os.environ, YOLO_OFFLINE="1", YOLO_CONFIG_DIR=str(work / "ultralytics"), PYTHONPATH="")
    torch_side = json.loads(
        subprocess.run(
            cmd, check=True, capture_output=True, text=True, env=env, cwd=str(work) if work.exists() else None
        )
        .stdout.strip()
        .splitlines()[-1]
    )
    options = ort.SessionOptions()
    options.intra_op_num_threads = torch_side["threads"]
    ours, reference = {}, {}
    for size in sizes:
        session = ort.InferenceSession(torch_side["onnx"][str(size)], options, providers=["CPUExecutionProvider"])
        x = np.random.default_rng(0).random((1, 3, size, size), dtype=np.float32)
        name = session.get_inputs()[0].name
        for _ in range(3):
            session.run(None, {name: x})
        ours[size] = median_ms(lambda session=session, name=name, x=x: session.run(None, {name: x}), repeats=20)
        reference[size] = torch_side["forward_ms"][str(size)]
        print(
            f"  segmentation {size}: ONNX Runtime {ours[size]:.1f} ms, PyTorch {reference[size]:.1f} ms "
            f"(ratio {reference[size] / ours[size]:.2f})",
            file=sys.stderr,
        )
    frame, _ = _colour_frame()
    end_to_end = median_ms(lambda: segmenter.segment(frame), repeats=10)
    return figures(
        ours_ms=ours[model_size],
        reference=f"PyTorch {torch_side['torch']} forward of the same model",
        reference_ms=reference[model_size],
        target_ratio=None,
        model_size=model_size,
        ours_640_ms=ours[640],
        reference_640_ms=reference[640],
        ratio_640=reference[640] / ours[640],
        end_to_end_ms=end_to_end,
        threads=torch_side["threads"],
    )


def _colour_frame():
    world = SimWorld.build("orange", 15, 3)
    world.settle()
    frame = world.render("top_view")
    world.close()
    return np.ascontiguousarray(frame.rgb[..., ::-1]), frame.intrinsics
