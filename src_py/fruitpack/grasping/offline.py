"""`fruitpack detect-grasps`: grasps from recorded frames alone, no sim and no robot: a colour
image, its aligned 16-bit depth image (mm), the camera's intrinsics (a ROS camera_info YAML, as
camera_calibration writes it) and, where known, the camera's pose in world (the workcell's
checks need it: the crate as the pick region, the approach pointing down, the walls; without
one the pipeline's initial view is assumed, where sim-snapshot and the loop take their first
frame). The same segmentation, cloud registration and detector as the grasp service."""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np
import yaml

from fruitpack.robot.transforms import mat_to_quat


@dataclass
class Frames:
    bgr: np.ndarray  # (H, W, 3) uint8
    depth: np.ndarray  # (H, W) float32, metres (0: none)
    K: np.ndarray  # (3, 3)
    T_world_camera: np.ndarray  # 4x4, the optical frame in world


def read_camera_info(path: Path) -> tuple[np.ndarray, int, int]:
    """(K, width, height) from a camera_info YAML (camera_calibration's format)."""
    data = yaml.safe_load(Path(path).read_text())
    try:
        K = np.asarray(data["camera_matrix"]["data"], float).reshape(3, 3)
        width, height = int(data["image_width"]), int(data["image_height"])
    except (KeyError, TypeError, ValueError) as err:
        raise ValueError(f"{path}: not a camera_info YAML (camera_matrix, image_width, image_height): {err}") from None
    if not (np.all(np.isfinite(K)) and K[0, 0] > 0 and K[1, 1] > 0):
        raise ValueError(f"{path}: the camera matrix has no valid focal lengths")
    return K, width, height


def camera_info_yaml(K: np.ndarray, width: int, height: int, name: str = "camera") -> str:
    """A camera_info YAML of a pinhole camera without distortion (what the sim's camera is)."""
    P = np.hstack([np.asarray(K, float), np.zeros((3, 1))])
    doc = {
        "image_width": int(width),
        "image_height": int(height),
        "camera_name": name,
        "camera_matrix": {"rows": 3, "cols": 3, "data": [float(v) for v in np.ravel(K)]},
        "distortion_model": "plumb_bob",
        "distortion_coefficients": {"rows": 1, "cols": 5, "data": [0.0] * 5},
        "rectification_matrix": {"rows": 3, "cols": 3, "data": [float(v) for v in np.eye(3).ravel()]},
        "projection_matrix": {"rows": 3, "cols": 4, "data": [float(v) for v in P.ravel()]},
    }
    return yaml.safe_dump(doc, sort_keys=False)


def read_frames(colour: Path, depth: Path, camera_info: Path, camera_pose: np.ndarray) -> Frames:
    """The three files and the camera's pose in world (T_world_optical) checked against each
    other; ValueError saying what is wrong."""
    bgr = cv2.imread(str(colour), cv2.IMREAD_COLOR)
    if bgr is None:
        raise ValueError(f"{colour}: not an image")
    raw = cv2.imread(str(depth), cv2.IMREAD_UNCHANGED)
    if raw is None:
        raise ValueError(f"{depth}: not an image")
    if raw.dtype != np.uint16 or raw.ndim != 2:
        raise ValueError(f"{depth}: a depth image is one 16-bit channel in mm (got {raw.dtype}, {raw.ndim} dims)")
    K, width, height = read_camera_info(camera_info)
    if bgr.shape[:2] != (height, width) or raw.shape != (height, width):
        raise ValueError(
            f"the colour ({bgr.shape[1]}x{bgr.shape[0]}), depth ({raw.shape[1]}x{raw.shape[0]}) and camera_info "
            f"({width}x{height}) sizes differ: the depth must be aligned to the colour image"
        )
    T = np.asarray(camera_pose, float)
    if T.shape != (4, 4) or not np.all(np.isfinite(T)):
        raise ValueError("the camera pose must be a finite 4x4 transform")
    return Frames(bgr, raw.astype(np.float32) / 1000.0, K, T)


def detect(frames: Frames, generator: str | None = None) -> dict:
    """Segmentation, cloud, grasps: SPEC's detect-grasps JSON (poses in the optical frame as
    [x, y, z, qw, qx, qy, qz], best first) and what is needed to draw them."""
    from fruitpack import _core
    from fruitpack.grasping.detection import detector_from_config
    from fruitpack.vision.roi import crate_box, project_box
    from fruitpack.vision.segmentation import instance_image, make_segmenter

    t0 = time.perf_counter()
    h, w = frames.depth.shape
    segmenter = make_segmenter("onnx")
    # the crate's region wherever it shows (grasps come from there; the loop's segmentation node
    # may look at the tray instead from a pose that sees both)
    found_box = project_box(*crate_box(), frames.T_world_camera, frames.K, w, h)
    region = None if found_box is None else found_box[0]
    found = [i for i in segmenter.segment(frames.bgr, region) if i.score >= 0.5]
    instances = instance_image(found, (h, w))
    points, _ = _core.CloudRegistration().process(frames.depth, frames.K)
    points = np.asarray(points, float)
    det = detector_from_config(generator).detect(points, frames.K, instances, 0, frames.T_world_camera)
    latency_ms = 1e3 * (time.perf_counter() - t0)
    out = {
        "success": bool(det.success),
        "message": det.message,
        "instances": len(found),
        "points": len(points),
        "target_id": int(det.target_id),
        "grasps": [],
        "latency_ms": latency_ms,
        "_detection": det,
        "_points": points,
        "_instances": instances,
    }
    if det.success:
        g = det.selection.grasps
        out["grasps"] = [
            {
                "pose": [*map(float, T[:3, 3]), *map(float, mat_to_quat(T[:3, :3]))],
                "score": float(s),
                "width": float(wd),
            }
            for T, s, wd in zip(g.poses, g.scores, g.widths)
        ]
    return out


def write_outputs(out_dir: Path, result: dict) -> dict:
    """grasps.json and grasps.png (the cloud, the target, the best candidates) in out_dir; the
    JSON's content (without the private fields)."""
    import json

    from fruitpack.grasping.preview import write_preview

    out_dir.mkdir(parents=True, exist_ok=True)
    public = {k: v for k, v in result.items() if not k.startswith("_")}
    (out_dir / "grasps.json").write_text(json.dumps(public, indent=1) + "\n")
    det = result["_detection"]
    if det.success:
        write_preview(out_dir / "grasps.png", result["_points"], det.target_flags, det.selection.grasps)
    return public
