"""`fruitpack eval-grasps`: grasp generators on fresh crate scenes, executed with the
free-floating hand (the VGN clutter protocol, one attempt a scene).

Per scene (seeds `seed` .. `seed + scenes - 1`, below the training seeds): settle, render the
top view with the sensor model, segment it (the shipped model, or the sim's true masks with
`perception="truth"` to isolate grasping from segmentation), register the cloud (C++), rank
the fruit found by exposure (mask area) and, for up to MAX_TARGETS of the most exposed, ask
the generator and the selection for a grasp; the first fruit that gets one is attempted. A
scene where none gets a grasp is a failure (SPEC)."""

from __future__ import annotations

import json
import sys
import time
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Dict, List, Optional

import numpy as np
from tqdm import tqdm

from fruitpack.datasets import TRAINING_SEED_START
from fruitpack.grasping.generators import make_generator
from fruitpack.grasping.scoring import make_scorer, select
from fruitpack.grasping.trial import FreeHandTrial

MAX_TARGETS = 3
SCENE_COUNT = 10


@dataclass
class SceneOutcome:
    seed: int
    success: bool
    reason: str
    candidates: int
    inference_ms: float
    target_fruit: int = -1
    lifted_mm: float = 0.0


def target_flags(points: np.ndarray, mask: np.ndarray, K: np.ndarray) -> np.ndarray:
    """Cloud points (camera frame) that project into the mask."""
    z = points[:, 2]
    u = np.round(K[0, 0] * points[:, 0] / z + K[0, 2]).astype(int)
    v = np.round(K[1, 1] * points[:, 1] / z + K[1, 2]).astype(int)
    h, w = mask.shape
    inside = (u >= 0) & (u < w) & (v >= 0) & (v < h) & (z > 0)
    flags = np.zeros(len(points), bool)
    flags[inside] = mask[v[inside], u[inside]]
    return flags


def candidate_masks(frame, segmenter) -> List[np.ndarray]:
    """Fruit masks, most exposed (largest) first: from the segmenter, or the true masks."""
    if segmenter is None:
        labels = [l for l in np.unique(frame.instances) if l != 0]
        masks = [frame.instances == l for l in labels]
    else:
        masks = [i.mask for i in segmenter.segment(np.ascontiguousarray(frame.rgb[..., ::-1])) if i.score >= 0.5]
    return sorted(masks, key=lambda m: -int(m.sum()))


def run_scene(fruit: str, seed: int, generator, segmenter, scorer) -> SceneOutcome:
    from fruitpack import _core
    from fruitpack.sim.world import SimWorld

    world = SimWorld.build(fruit, SCENE_COUNT, seed, robot="free_hand")
    try:
        world.settle()
        frame = world.render("top_view")
        K = frame.intrinsics.K
        points, _ = _core.CloudRegistration().process(frame.depth, K)
        t0 = time.perf_counter()
        candidates, chosen, mask_used = 0, None, None
        for mask in candidate_masks(frame, segmenter)[:MAX_TARGETS]:
            flags = target_flags(points, mask, K)
            grasps = generator.generate(points, flags, frame.camera_pose)
            candidates += len(grasps)
            sel = select(grasps, points, flags, frame.camera_pose, scorer=scorer)
            if len(sel.grasps):
                chosen, mask_used = sel, mask
                break
        inference_ms = (time.perf_counter() - t0) * 1e3
        if chosen is None:
            return SceneOutcome(seed, False, "no grasp", candidates, inference_ms)
        # The fruit the mask shows most of is the one the trial judges.
        counts = np.bincount(frame.instances[mask_used].ravel(), minlength=len(world.fruit_body_ids) + 1)
        counts[0] = 0
        target = int(np.argmax(counts)) - 1
        if target < 0:
            return SceneOutcome(seed, False, "the chosen mask covers no fruit", candidates, inference_ms)
        T_world = frame.camera_pose @ chosen.grasps.poses[0]
        result = FreeHandTrial(world).run(T_world, float(chosen.grasps.widths[0]), target)
        return SceneOutcome(seed, result.success, result.reason, candidates, inference_ms, target, result.lifted_mm)
    finally:
        world.close()


def evaluate(fruit: str, scenes: int, seed: int, generator: str, perception: str = "model",
             out: Optional[Path] = None) -> Dict:
    if seed + scenes > TRAINING_SEED_START:
        raise ValueError(f"evaluation seeds must stay below {TRAINING_SEED_START} (the training data's)")
    if perception not in ("model", "truth"):
        raise ValueError("perception must be 'model' or 'truth'")
    segmenter = None
    if perception == "model":
        from fruitpack.vision.segmentation import make_segmenter

        segmenter = make_segmenter("onnx")
    gen = make_generator(generator)
    scorer = make_scorer()
    outcomes = []
    progress = tqdm(range(seed, seed + scenes), desc=f"eval-grasps {generator} {fruit}", file=sys.stderr)
    for s in progress:
        outcomes.append(run_scene(fruit, s, gen, segmenter, scorer))
        progress.set_postfix(success=f"{np.mean([o.success for o in outcomes]):.2f}")
    result = {
        "fruit": fruit, "generator": generator, "perception": perception, "scenes": scenes, "seed": seed,
        "attempts": int(sum(o.reason != "no grasp" for o in outcomes)),
        "success_rate": float(np.mean([o.success for o in outcomes])),
        "no_grasp_rate": float(np.mean([o.reason == "no grasp" for o in outcomes])),
        "mean_candidates": float(np.mean([o.candidates for o in outcomes])),
        "inference_ms": float(np.mean([o.inference_ms for o in outcomes])),
        "reasons": {r: sum(o.reason == r for o in outcomes) for r in sorted({o.reason for o in outcomes})},
    }
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
        with open(out / f"eval_grasps_{generator}_{fruit}.jsonl", "w") as f:
            for o in outcomes:
                f.write(json.dumps(asdict(o)) + "\n")
        (out / f"eval_grasps_{generator}_{fruit}.json").write_text(json.dumps(result, indent=1) + "\n")
    return result
