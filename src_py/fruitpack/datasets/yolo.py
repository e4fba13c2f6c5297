"""`fruitpack gen-yolo-data`: segmentation training images from the simulation, labelled in
ultralytics' YOLO-seg format (one class per fruit kind, polygons normalised to [0, 1]).

Each settled scene (in the realism profile: field by default, the irregular shapes, drawn light
and sensor artefacts the pipeline sees) is rendered from several camera poses over the crate
(top views jittered in position, height and aim) and now and then over the empty tray; lighting
and fruit colours vary per seed. Every other banana scene is a heap (sim.scene layout "heap":
touching, overlapping bananas, where instances are hardest to split). Each image is cropped to the crate's (or tray's) projected region, which is what
the segmenter looks at (`vision.roi`). Instances that show only a sliver (fewer than MIN_PIXELS pixels, or thinner than MIN_SIDE pixels) are left out.
About VAL_SHARE of the images, drawn at random, go to the validation split (every kind in it)."""

from __future__ import annotations

import json
import sys
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np
from tqdm import tqdm

from fruitpack.datasets import TRAINING_SEED_START
from fruitpack.sim.world import SimWorld
from fruitpack.vision.roi import Region, work_region
from fruitpack.workcell import FRUIT_KINDS, crate, load_workcell

MIN_PIXELS = 150
MIN_SIDE = 6
VIEWS_PER_SCENE = 4
VAL_SHARE = 0.1
TRAY_EVERY = 7
# Training scenes hold bananas twice as often as each other kind: piles of long, same-yellow
# bananas are the hardest to split into instances. Evaluation keeps one cycle of FRUIT_KINDS.
TRAINING_KINDS = tuple(FRUIT_KINDS) + ("banana",)


MIN_PIECE_PIXELS = 20


def _merge_pieces(pieces):
    """One polygon for an instance seen in several pieces (a banana behind another): the
    biggest piece, with a detour out to each other piece and back along the same bridge, from
    its nearest point (the bridges enclose no area, so the filled polygon is the pieces)."""
    main = pieces[0]
    detours = {}
    for piece in pieces[1:]:
        d = np.linalg.norm(main[:, None, :] - piece[None, :, :], axis=2)
        i, j = np.unravel_index(np.argmin(d), d.shape)
        detours.setdefault(int(i), []).append(np.vstack([np.roll(piece, -j, axis=0), piece[j : j + 1]]))
    path = []
    for i, p in enumerate(main):
        path.append(p[None])
        for detour in detours.get(i, []):
            path += [detour, p[None]]
    return np.vstack(path)


def instance_polygons(instances: np.ndarray):
    """(fruit index, polygon (N, 2) in pixels) for each visible instance; an instance in
    several pieces gets one polygon joining them (the YOLO-seg format has one per line)."""
    out = []
    for label in np.unique(instances):
        if label == 0:
            continue
        mask = (instances == label).astype(np.uint8)
        if mask.sum() < MIN_PIXELS:
            continue
        contours, _ = cv2.findContours(mask, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)
        contours = sorted(contours, key=cv2.contourArea, reverse=True)
        x, y, w, h = cv2.boundingRect(np.vstack(contours))
        if min(w, h) < MIN_SIDE:
            continue
        pieces = [
            cv2.approxPolyDP(c, 1.0, True).reshape(-1, 2).astype(np.float64)
            for c in contours
            if cv2.contourArea(c) >= MIN_PIECE_PIXELS or c is contours[0]
        ]
        pieces = [p for p in pieces if len(p) >= 3]
        if pieces:
            out.append((int(label) - 1, _merge_pieces(pieces)))
    return out


def yolo_label_lines(polygons, classes, width: int, height: int):
    lines = []
    for index, poly in polygons:
        norm = poly / np.array([width, height], dtype=float)
        norm = np.clip(norm, 0.0, 1.0)
        lines.append(" ".join([str(classes[index])] + [f"{v:.6f}" for v in norm.ravel()]))
    return lines


@dataclass
class Sample:
    """One rendered view: jittered colour image, the true instance map (fruit id + 1) and the
    class of every fruit of its scene; `world` stays open only while the sample is in use."""

    rgb: np.ndarray
    instances: np.ndarray
    class_of: list[int]
    scene_seed: int
    view: str
    world: SimWorld
    region: Region | None = None  # what the segmenter looks at (vision.roi.work_region)

    def cropped(self) -> tuple[np.ndarray, np.ndarray]:
        """Colour and instance images inside the region, as the model sees them."""
        if self.region is None:
            return self.rgb, self.instances
        x0, y0, x1, y1 = self.region
        return self.rgb[y0:y1, x0:x1], self.instances[y0:y1, x0:x1]


def _jittered_view(rng: np.random.Generator, over: str):
    """Eye and target over the crate (heights around the pipeline's top view, some tilt) or
    over the tray (plain negatives: markers, ridges, no fruit)."""
    if over == "tray":
        t = load_workcell()["tray"]["center"]
        centre = np.array([t[0], t[1], 0.0])
        eye = centre + [rng.uniform(-0.06, 0.06), rng.uniform(-0.06, 0.06), rng.uniform(0.35, 0.60)]
        return eye, centre + [rng.uniform(-0.04, 0.04), rng.uniform(-0.04, 0.04), 0.0]
    lo, hi = crate().inner_bounds()
    centre = (lo + hi) / 2
    eye = centre + [rng.uniform(-0.12, 0.12), rng.uniform(-0.10, 0.10), rng.uniform(0.33, 0.62)]
    return eye, centre + [rng.uniform(-0.05, 0.05), rng.uniform(-0.04, 0.04), 0.0]


def scene_layout(fruit: str, scene_seed: int, kinds: Sequence[str], heaps: bool) -> str:
    """ "heap" for every other banana scene (when heaps), else "random"."""
    return "heap" if heaps and fruit == "banana" and (scene_seed // len(kinds)) % 2 else "random"


def samples(
    images: int,
    seed: int,
    count_range=(6, 18),
    kinds: Sequence[str] = FRUIT_KINDS,
    realism: str = "nominal",
    heaps: bool = False,
) -> Iterator[Sample]:
    """`images` views of settled scenes from `seed` on, in the realism profile; one scene per
    VIEWS_PER_SCENE views, fruit kinds cycled through `kinds` by scene seed (banana heaps when
    `heaps`); every TRAY_EVERY-th view looks at the empty tray. Each sample carries the region
    the segmenter crops to."""
    rng = np.random.default_rng(seed)
    written, scene_seed = 0, seed
    while written < images:
        fruit = kinds[scene_seed % len(kinds)]
        count = int(rng.integers(count_range[0], count_range[1] + 1))
        layout = scene_layout(fruit, scene_seed, kinds, heaps)
        world = SimWorld.build(fruit, count, scene_seed, layout=layout, realism=realism)
        world.settle()
        class_of = [FRUIT_KINDS.index(f.kind) for f in world.scene.fruits]
        for _ in range(VIEWS_PER_SCENE):
            if written >= images:
                break
            over = "tray" if written % TRAY_EVERY == TRAY_EVERY - 1 else "crate"
            world.set_view_camera(*_jittered_view(rng, over))
            frame = world.render("top_view")
            rgb = frame.rgb.astype(np.float32)
            # Colour jitter beyond the scene's own lighting: gain and a small colour cast.
            rgb = rgb * rng.uniform(0.8, 1.2) + rng.normal(0.0, 6.0, size=3)
            rgb = np.clip(rgb, 0, 255).astype(np.uint8)
            region = work_region(frame.camera_pose, frame.intrinsics.K, *rgb.shape[1::-1])
            yield Sample(rgb, frame.instances, class_of, scene_seed, over, world, region)
            written += 1
        world.close()
        scene_seed += 1


def generate(
    images: int,
    seed: int,
    out: Path,
    count_range=(6, 18),
    allow_eval_seeds: bool = False,
    kinds: Sequence[str] = TRAINING_KINDS,
    realism: str = "field",
    heaps: bool = True,
) -> dict:
    if seed < TRAINING_SEED_START and not allow_eval_seeds:
        raise ValueError(
            f"training data uses seeds from {TRAINING_SEED_START} up (got {seed}); "
            "seeds below it are kept for tests and evaluation"
        )
    if images < 1:
        raise ValueError("images must be at least 1")
    for split in ("train", "val"):
        (out / "images" / split).mkdir(parents=True, exist_ok=True)
        (out / "labels" / split).mkdir(parents=True, exist_ok=True)
    written, instances_total, last_seed = 0, 0, seed
    split_rng = np.random.default_rng([seed, 1])
    for sample in tqdm(
        samples(images, seed, count_range, kinds, realism, heaps), total=images, desc="gen-yolo-data", file=sys.stderr
    ):
        rgb, instances = sample.cropped()
        h, w = instances.shape
        lines = yolo_label_lines(instance_polygons(np.ascontiguousarray(instances)), sample.class_of, w, h)
        split = "val" if split_rng.random() < VAL_SHARE else "train"
        name = f"{sample.scene_seed:08d}_{written:06d}"
        cv2.imwrite(
            str(out / "images" / split / f"{name}.png"), cv2.cvtColor(np.ascontiguousarray(rgb), cv2.COLOR_RGB2BGR)
        )
        (out / "labels" / split / f"{name}.txt").write_text("\n".join(lines) + ("\n" if lines else ""))
        instances_total += len(lines)
        written += 1
        last_seed = sample.scene_seed
    (out / "data.yaml").write_text(
        f"path: {out.resolve()}\ntrain: images/train\nval: images/val\nnames:\n"
        + "".join(f"  {i}: {name}\n" for i, name in enumerate(FRUIT_KINDS))
    )
    summary = {
        "images": written,
        "instances": instances_total,
        "seed": seed,
        "scene_seeds": [seed, last_seed],
        "classes": list(FRUIT_KINDS),
        "realism": realism,
        "banana_heaps": heaps,
        "out": str(out),
    }
    (out / "summary.json").write_text(json.dumps(summary, indent=1) + "\n")
    return summary
