"""`fruitpack gen-defect-data`: the defect detector's training crops from the simulation.

Each scene is a field-profile crate of apples (seeds from DEFECT_SEED_START up) whose defects are
drawn again from realism.yaml's with every share times `boost`, so that defects are common enough
to learn (evaluation keeps the profile's own shares). For every fruit: its crop in the crate's
top view and in each inspection camera's view, held as a top-down grasp at a random yaw would
hold it (sim.inspection), with per-pixel labels from the sim (grading.skin_map.CLASSES: only this
fruit's pixels are skin or defect). Shards of SHARD_SCENES scenes are written whole, so a killed
run resumes from the shards it has."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
from tqdm import tqdm

from fruitpack.datasets import DEFECT_SEED_START
from fruitpack.grading.crops import crop_box, crop_labels, detector_input

FRUIT_PER_SCENE = 15
SHARD_SCENES = 10
DEFAULT_BOOST = 8.0


def boosted_defects(cfg: dict, boost: float) -> dict:
    return {k: dict(v, share=min(1.0, v["share"] * boost)) for k, v in cfg.items()}


def scene_crops(seed: int, boost: float = DEFAULT_BOOST, fruit: str = "apple") -> dict[str, np.ndarray]:
    """Crops of one scene: x (N, 4, CROP, CROP) float16, y (N, CROP, CROP) int8, view (N,) int8
    (0 the crate's top view, 1.. the inspection cameras), fruit (N,) int16."""
    from fruitpack.sim.defects import draw_defects
    from fruitpack.sim.inspection import fruit_views, inspection_cameras
    from fruitpack.sim.realism import load_realism
    from fruitpack.sim.scene import sample_scene
    from fruitpack.sim.world import SimWorld

    scene = sample_scene(fruit, FRUIT_PER_SCENE, seed, realism="field")
    rng = np.random.default_rng([seed, 0xDEF])
    cfg = boosted_defects(load_realism()["defects"][fruit], boost)
    for f in scene.fruits:
        d, c = draw_defects(cfg, f.colour, rng)
        f.defects = [dict(x.to_dict(), rgb=cc) for x, cc in zip(d, c)]
    world = SimWorld(scene, robot="free_hand")
    world.settle()
    xs, ys, views, fruits = [], [], [], []
    for i in range(len(scene.fruits)):
        if not world.inside_crate()[i]:
            continue
        found, radius = fruit_views(world, i, float(rng.uniform(-np.pi / 2, np.pi / 2)))
        for v in found:
            box = crop_box(v.frame.intrinsics.K, v.frame.camera_pose, v.centre, radius)
            if box is None:
                continue
            labels = np.where(v.frame.instances == i + 1, world.skin_labels(v.frame), 0).astype(np.int8)
            y = crop_labels(labels, box)
            if (y > 0).sum() < 50:  # hardly seen (buried in the crate)
                continue
            xs.append(detector_input(v.frame.rgb, box).astype(np.float16))
            ys.append(y)
            views.append(0 if v.camera.endswith("_view") else 1 + inspection_cameras().index(v.camera))
            fruits.append(i)
    world.close()
    return {"x": np.array(xs), "y": np.array(ys), "view": np.array(views, np.int8), "fruit": np.array(fruits, np.int16)}


def generate(out: Path, scenes: int, boost: float = DEFAULT_BOOST, seed0: int = DEFECT_SEED_START) -> dict:
    """Write shards of crops for `scenes` scenes into out/ (resuming), and out/summary.json."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    shards = range(0, scenes, SHARD_SCENES)
    for start in tqdm(shards, desc="defect data", unit="shard"):
        path = out / f"shard_{start // SHARD_SCENES:04d}.npz"
        if path.exists():
            continue
        parts = [scene_crops(seed0 + s, boost) for s in range(start, min(start + SHARD_SCENES, scenes))]
        kept = [(j, p) for j, p in enumerate(parts) if len(p["x"])]
        if not kept:
            raise RuntimeError(f"scenes {seed0 + start} to {seed0 + start + len(parts) - 1} gave no crop")
        merged = {k: np.concatenate([p[k] for _, p in kept]) for k in parts[0]}
        merged["seed"] = np.concatenate([np.full(len(p["x"]), seed0 + start + j) for j, p in kept])
        tmp = path.with_suffix(".tmp.npz")
        np.savez_compressed(tmp, **merged)
        tmp.rename(path)  # a shard is there whole or not at all
    counts = np.zeros(5, np.int64)
    n = 0
    for path in [out / f"shard_{start // SHARD_SCENES:04d}.npz" for start in shards]:
        y = np.load(path)["y"]
        counts += np.bincount(y.ravel(), minlength=5)
        n += len(y)
    summary = {"scenes": scenes, "seed0": seed0, "boost": boost, "crops": n, "pixels_per_class": counts.tolist()}
    (out / "summary.json").write_text(json.dumps(summary, indent=1) + "\n")
    return summary
