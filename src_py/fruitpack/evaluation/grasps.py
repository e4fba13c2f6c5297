"""`fruitpack eval-grasps`: grasp generators on fresh crate scenes, executed with the
free-floating hand (the VGN clutter protocol, one attempt a scene).

Per scene (seeds `seed` .. `seed + scenes - 1`, below the training seeds): settle, render the
top view with the sensor model, segment it (the shipped model, or the sim's true masks with
`perception="truth"` to isolate grasping from segmentation), register the cloud (C++) and ask
the grasp detector to choose the target among the most exposed fruit (fruitpack.yaml's
target_candidates and target_policy), the same code path as the grasp service; its best grasp is attempted. A scene where
none gets a grasp is a failure (SPEC)."""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from tqdm import tqdm

from fruitpack.datasets import TRAINING_SEED_START
from fruitpack.evaluation.grasp_trial import FreeHandTrial
from fruitpack.grasping.detection import GraspDetector, detector_from_config
from fruitpack.results import write_results
from fruitpack.sim.realism import provenance
from fruitpack.stats import paired_difference, wilson_interval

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


def instance_image(frame, segmenter) -> np.ndarray:
    """The instance id image: the segmenter's (instances scored at least 0.5), or the truth."""
    if segmenter is None:
        return frame.instances.astype(np.uint8)
    from fruitpack.vision.roi import work_region
    from fruitpack.vision.segmentation import instance_image as ids

    region = work_region(frame.camera_pose, frame.intrinsics.K, frame.intrinsics.width, frame.intrinsics.height)
    found = [i for i in segmenter.segment(np.ascontiguousarray(frame.rgb[..., ::-1]), region) if i.score >= 0.5]
    return ids(found, frame.instances.shape)


def run_scene(fruit: str, seed: int, detector: GraspDetector, segmenter, realism: str = "nominal") -> SceneOutcome:
    from fruitpack import _core
    from fruitpack.sim.world import SimWorld

    world = SimWorld.build(fruit, SCENE_COUNT, seed, robot="free_hand", realism=realism)
    try:
        world.settle()
        frame = world.render("top_view")
        points, _ = _core.CloudRegistration().process(frame.depth, frame.intrinsics.K)
        instances = instance_image(frame, segmenter)
        t0 = time.perf_counter()
        det = detector.detect(points, frame.intrinsics.K, instances, 0, frame.camera_pose)
        inference_ms = (time.perf_counter() - t0) * 1e3
        if not det.success:
            return SceneOutcome(seed, False, "no grasp", det.candidates, inference_ms)
        # The fruit the chosen instance shows most of is the one the trial judges.
        counts = np.bincount(
            frame.instances[instances == det.target_id].ravel(), minlength=len(world.fruit_body_ids) + 1
        )
        counts[0] = 0
        target = int(np.argmax(counts)) - 1
        if counts.max() == 0:
            return SceneOutcome(seed, False, "the chosen instance covers no fruit", det.candidates, inference_ms)
        grasps = det.selection.grasps
        result = FreeHandTrial(world).run(frame.camera_pose @ grasps.poses[0], float(grasps.widths[0]), target)
        return SceneOutcome(seed, result.success, result.reason, det.candidates, inference_ms, target, result.lifted_mm)
    finally:
        world.close()


def evaluate(
    fruit: str,
    scenes: int,
    seed: int,
    generator: str,
    perception: str = "model",
    out: Path | None = None,
    realism: str = "nominal",
) -> dict:
    """One generator, or generator "all": every registered one on the same scenes, each with its
    own result under `generators` and, per pair, the paired difference of their success
    (network minus geometric: the same scenes, per scene) with its 95 % interval."""
    if generator == "all":
        from fruitpack.grasping.registry import GENERATORS

        runs = {g: _evaluate_one(fruit, scenes, seed, g, perception, out, realism) for g in sorted(GENERATORS)}
        names = sorted(runs)
        paired = {}
        for a in names:
            for b in names:
                if a < b:
                    first, second = (a, b) if a == "network" else (b, a)
                    d, ci = paired_difference(
                        [float(o.success) for o in runs[first][1]], [float(o.success) for o in runs[second][1]]
                    )
                    paired[f"{first}_minus_{second}_success"] = d
                    paired[f"{first}_minus_{second}_success_ci95"] = ci
        return {
            "fruit": fruit,
            "generator": "all",
            "perception": perception,
            "scenes": scenes,
            "seed": seed,
            "generators": {g: r for g, (r, _) in runs.items()},
            "paired": paired,
            **provenance(realism),
        }
    return _evaluate_one(fruit, scenes, seed, generator, perception, out, realism)[0]


def _evaluate_one(fruit, scenes, seed, generator, perception, out, realism) -> tuple[dict, list[SceneOutcome]]:
    if seed + scenes > TRAINING_SEED_START:
        raise ValueError(f"evaluation seeds must stay below {TRAINING_SEED_START} (the training data's)")
    if perception not in ("model", "truth"):
        raise ValueError("perception must be 'model' or 'truth'")
    segmenter = None
    if perception == "model":
        from fruitpack.vision.segmentation import make_segmenter

        segmenter = make_segmenter("onnx")
    detector = detector_from_config(generator)
    outcomes = []
    progress = tqdm(range(seed, seed + scenes), desc=f"eval-grasps {generator} {fruit}", file=sys.stderr)
    for s in progress:
        outcomes.append(run_scene(fruit, s, detector, segmenter, realism))
        progress.set_postfix(success=f"{np.mean([o.success for o in outcomes]):.2f}")
    result = {
        "fruit": fruit,
        "generator": generator,
        "perception": perception,
        "scenes": scenes,
        "seed": seed,
        "attempts": int(sum(o.reason != "no grasp" for o in outcomes)),
        "success_rate": float(np.mean([o.success for o in outcomes])),
        "success_rate_ci95": wilson_interval(sum(o.success for o in outcomes), len(outcomes)),
        "no_grasp_rate": float(np.mean([o.reason == "no grasp" for o in outcomes])),
        "mean_candidates": float(np.mean([o.candidates for o in outcomes])),
        "inference_ms": float(np.mean([o.inference_ms for o in outcomes])),
        "reasons": {r: sum(o.reason == r for o in outcomes) for r in sorted({o.reason for o in outcomes})},
        **provenance(realism),
    }
    if out is not None:
        write_results(out, f"eval_grasps_{generator}_{fruit}", outcomes, result)
    return result, outcomes
