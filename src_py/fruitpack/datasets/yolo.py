"""`fruitpack gen-yolo-data`: segmentation training images from the simulation, labelled in
ultralytics' YOLO-seg format (one class per fruit kind, polygons normalised to [0, 1]).

Each settled scene is rendered from several camera poses over the crate (top views jittered
in position, height and aim); lighting and fruit colours vary per seed; instances that show
only a sliver (fewer than MIN_PIXELS pixels, or thinner than MIN_SIDE pixels) are left out.
Every MAX_VAL_EVERY-th image goes to the validation split."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import cv2
import numpy as np
from tqdm import tqdm

from fruitpack.datasets import TRAINING_SEED_START
from fruitpack.sim.world import SimWorld
from fruitpack.workcell import FRUIT_KINDS, crate

MIN_PIXELS = 150
MIN_SIDE = 6
VIEWS_PER_SCENE = 4
VAL_EVERY = 10


def instance_polygons(instances: np.ndarray):
    """(fruit index, polygon (N, 2) in pixels) for each visible instance, biggest outline."""
    out = []
    for label in np.unique(instances):
        if label == 0:
            continue
        mask = (instances == label).astype(np.uint8)
        if mask.sum() < MIN_PIXELS:
            continue
        contours, _ = cv2.findContours(mask, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)
        contour = max(contours, key=cv2.contourArea)
        x, y, w, h = cv2.boundingRect(contour)
        if min(w, h) < MIN_SIDE or len(contour) < 3:
            continue
        poly = cv2.approxPolyDP(contour, 1.0, True).reshape(-1, 2)
        if len(poly) >= 3:
            out.append((int(label) - 1, poly.astype(np.float64)))
    return out


def yolo_label_lines(polygons, classes, width: int, height: int):
    lines = []
    for index, poly in polygons:
        norm = poly / np.array([width, height], dtype=float)
        norm = np.clip(norm, 0.0, 1.0)
        lines.append(" ".join([str(classes[index])] + [f"{v:.6f}" for v in norm.ravel()]))
    return lines


def generate(images: int, seed: int, out: Path, count_range=(6, 18), allow_eval_seeds: bool = False) -> dict:
    if seed < TRAINING_SEED_START and not allow_eval_seeds:
        raise ValueError(f"training data uses seeds from {TRAINING_SEED_START} up (got {seed}); "
                         "seeds below it are kept for tests and evaluation")
    if images < 1:
        raise ValueError("images must be at least 1")
    rng = np.random.default_rng(seed)
    for split in ("train", "val"):
        (out / "images" / split).mkdir(parents=True, exist_ok=True)
        (out / "labels" / split).mkdir(parents=True, exist_ok=True)
    lo, hi = crate().inner_bounds()
    centre = (lo + hi) / 2
    written, instances_total, scene_seed = 0, 0, seed
    progress = tqdm(total=images, desc="gen-yolo-data", file=sys.stderr)
    while written < images:
        fruit = FRUIT_KINDS[scene_seed % len(FRUIT_KINDS)]
        count = int(rng.integers(count_range[0], count_range[1] + 1))
        world = SimWorld.build(fruit, count, scene_seed)
        world.settle()
        class_of = [FRUIT_KINDS.index(f.kind) for f in world.scene.fruits]
        for _ in range(VIEWS_PER_SCENE):
            if written >= images:
                break
            eye = centre + [rng.uniform(-0.08, 0.08), rng.uniform(-0.08, 0.08), rng.uniform(0.40, 0.70)]
            target = centre + [rng.uniform(-0.05, 0.05), rng.uniform(-0.04, 0.04), 0.0]
            world.set_view_camera(eye, target)
            frame = world.render("top_view")
            rgb = frame.rgb.astype(np.float32)
            # Colour jitter beyond the scene's own lighting: gain and a small colour cast.
            rgb = rgb * rng.uniform(0.8, 1.2) + rng.normal(0.0, 6.0, size=3)
            rgb = np.clip(rgb, 0, 255).astype(np.uint8)
            polys = instance_polygons(frame.instances)
            split = "val" if written % VAL_EVERY == VAL_EVERY - 1 else "train"
            name = f"{scene_seed:08d}_{written:06d}"
            cv2.imwrite(str(out / "images" / split / f"{name}.png"), cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR))
            lines = yolo_label_lines(polys, class_of, frame.intrinsics.width, frame.intrinsics.height)
            (out / "labels" / split / f"{name}.txt").write_text("\n".join(lines) + ("\n" if lines else ""))
            instances_total += len(lines)
            written += 1
            progress.update(1)
        world.close()
        scene_seed += 1
    progress.close()
    (out / "data.yaml").write_text(
        f"path: {out.resolve()}\ntrain: images/train\nval: images/val\nnames:\n"
        + "".join(f"  {i}: {name}\n" for i, name in enumerate(FRUIT_KINDS)))
    summary = {"images": written, "instances": instances_total, "seed": seed, "scene_seeds": [seed, scene_seed - 1],
               "classes": list(FRUIT_KINDS), "out": str(out)}
    (out / "summary.json").write_text(json.dumps(summary, indent=1) + "\n")
    return summary
