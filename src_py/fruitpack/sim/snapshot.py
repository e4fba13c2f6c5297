"""`fruitpack sim-snapshot`: build and settle a scene, render the top view, write it to disk."""

from __future__ import annotations

import json
import time
from pathlib import Path

import cv2
import numpy as np
import yaml

from fruitpack.sim.world import SimWorld
from fruitpack.workcell import crate, tray

MIN_VISIBLE_PIXELS = 50


def write_frame(out: Path, frame) -> None:
    out.mkdir(parents=True, exist_ok=True)
    cv2.imwrite(str(out / "colour.png"), cv2.cvtColor(frame.rgb, cv2.COLOR_RGB2BGR))
    depth_mm = np.clip(np.round(frame.depth * 1000.0), 0, 65535).astype(np.uint16)
    cv2.imwrite(str(out / "depth.png"), depth_mm)
    cv2.imwrite(str(out / "instances.png"), frame.instances.astype(np.uint16))


def take_snapshot(
    fruit: str,
    count: int,
    seed: int,
    out: Path,
    ideal_depth: bool = False,
    camera: str = "top_view",
    robot: str = "arm",
) -> dict:
    """robot: the arm (the cell as it is) or "free_hand" (the scene eval-grasps and the grasp
    trials build: the same seed settles the same way there)."""
    t0 = time.perf_counter()
    world = SimWorld.build(fruit, count, seed, ideal_depth=ideal_depth, robot=robot)
    settle = world.settle()
    settle_s = time.perf_counter() - t0
    frame = world.render(camera)
    write_frame(out, frame)
    ids, pixels = np.unique(frame.instances[frame.instances > 0], return_counts=True)
    visible = int(np.sum(pixels >= MIN_VISIBLE_PIXELS))
    t = tray()
    K = frame.intrinsics
    scene = {
        "generator_version": world.scene.generator_version,
        "crate_inner_size": crate().inner_size.tolist(),  # an input of the scene, from workcell.yaml
        "fruit": fruit,
        "count": count,
        "seed": seed,
        "fruits": world.ground_truth(),
        "tray_cells": [
            {"row": r, "col": c, "position": t.cell_center_world(r, c).tolist()} for r, c in t.fruit_cells()
        ],
        "tray_pose": t.pose().tolist(),
        "camera": {
            "name": camera,
            "pose_world_optical": frame.camera_pose.tolist(),
            "width": K.width,
            "height": K.height,
            "K": K.K.tolist(),
            "depth_unit": "mm (16-bit PNG), 0 = no depth",
            "ideal_depth": ideal_depth,
        },
        "scene_spec": world.scene.to_dict(),
    }
    (out / "scene.json").write_text(json.dumps(scene, indent=1) + "\n")
    # what `fruitpack detect-grasps` takes besides the images: the intrinsics as a camera_info
    # YAML, the optical frame's pose in world
    from fruitpack.grasping.offline import camera_info_yaml

    (out / "camera_info.yaml").write_text(camera_info_yaml(K.K, K.width, K.height, camera))
    (out / "camera_pose.yaml").write_text(yaml.safe_dump({"T_world_optical": frame.camera_pose.tolist()}))
    world.close()
    return {
        "fruit": fruit,
        "count": count,
        "seed": seed,
        "settled": bool(settle["settled"]),
        "max_speed_mm_s": settle["max_speed_mm_s"],
        "inside_crate": int(world.inside_crate().sum()),
        "max_penetration_mm": world.max_penetration() * 1000.0,
        "visible_fruit": visible,
        "settle_s": settle_s,
    }
