"""`fruitpack gen-grasp-data`: training data for the grasp network from settled crate scenes.

Per scene: analytic antipodal labels on the true fruit shapes (`evaluation.grasp_labels`); VIEWS
partial clouds rendered with the depth sensor model from jittered top views and registered
by the C++ CloudRegistration, as the pipeline sees them; each observed point within
LABEL_RADIUS of a positive grasp's contact takes that grasp's approach, baseline and width
(Contact-GraspNet's mapping, thesis figure 2.3). Each sample is the local region of one
visible fruit (the network's input), so a view gives up to REGIONS_PER_VIEW samples.

Label precision: TRIALS_PER_SCENE positives of each scene are tried with the free-floating hand
in MuJoCo (the same trial as eval-grasps) from the settled state; the share that holds is the
labels' measured precision, written to summary.json."""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

import mujoco
import numpy as np
from scipy.spatial import cKDTree
from tqdm import tqdm

from fruitpack.datasets import GRASP_SEED_START
from fruitpack.workcell import FRUIT_KINDS

LABEL_RADIUS = 0.005  # m
VIEWS = 3
REGIONS_PER_VIEW = 4
REGION_POINTS = 4096  # stored per sample; training draws NUM_POINTS of them
MIN_REGION_TARGET_POINTS = 150
TRIALS_PER_SCENE = 2
COUNT_RANGE = (8, 16)
# Apples are the evaluation's fruit; every kind is in the mix.
KIND_CYCLE = ("apple", "apple", "orange", "lemon", "peach", "banana")


def scene_kind(seed: int) -> str:
    return KIND_CYCLE[seed % len(KIND_CYCLE)]


def point_fruit(points: np.ndarray, instances: np.ndarray, K: np.ndarray) -> np.ndarray:
    """Fruit index of each camera-frame point by its pixel in the true instance image (-1: none)."""
    from fruitpack.grasping.detection import pixel_values

    return pixel_values(points, instances, K).astype(np.int32) - 1


def point_labels(points_world: np.ndarray, labels) -> dict[str, np.ndarray]:
    """Per point: contact (a positive grasp's contact within LABEL_RADIUS), and that grasp's
    approach, baseline (from this contact towards the other) and width, in world."""
    n = len(points_world)
    out = {
        "contact": np.zeros(n, bool),
        "approach": np.zeros((n, 3), np.float32),
        "baseline": np.zeros((n, 3), np.float32),
        "width": np.zeros(n, np.float32),
    }
    pos = np.nonzero(labels.positive)[0]
    if not len(pos):
        return out
    contacts, baselines = labels.contacts()
    c = contacts[pos].reshape(-1, 3)
    b = baselines[pos].reshape(-1, 3)
    grasp = np.repeat(pos, 2)
    dist, j = cKDTree(c).query(points_world, distance_upper_bound=LABEL_RADIUS)
    hit = np.isfinite(dist)
    g = grasp[j[hit]]
    out["contact"][hit] = True
    out["approach"][hit] = labels.poses[g, :3, 2]
    out["baseline"][hit] = b[j[hit]]
    out["width"][hit] = labels.widths[g]
    return out


def _snapshot(data):
    return {k: getattr(data, k).copy() for k in ("qpos", "qvel", "act", "mocap_pos", "mocap_quat", "ctrl")}, data.time


def _restore(model, data, snap):
    values, t = snap
    for k, v in values.items():
        getattr(data, k)[:] = v
    data.time = t
    mujoco.mj_forward(model, data)


def verify_labels(world, labels, rng: np.random.Generator, trials: int) -> list[bool]:
    """Try `trials` random positives with the free-floating hand, each from the settled state."""
    from fruitpack.evaluation.grasp_trial import FreeHandTrial
    from fruitpack.grasping.candidates import opening_for
    from fruitpack.grasping.scoring import gripper_geometry

    pos = np.nonzero(labels.positive)[0]
    if not len(pos):
        return []
    snap = _snapshot(world.data)
    outcomes = []
    for i in rng.choice(pos, size=min(trials, len(pos)), replace=False):
        opening = float(opening_for(labels.widths[i], gripper_geometry().max_opening))
        outcomes.append(FreeHandTrial(world).run(labels.poses[i], opening, int(labels.fruit[i])).success)
        _restore(world.model, world.data, snap)
    return outcomes


def regions_of_view(
    points: np.ndarray, fruit: np.ndarray, lab: dict[str, np.ndarray], T_world_cam: np.ndarray, rng: np.random.Generator
) -> list[dict[str, np.ndarray]]:
    """Local regions (network input frame: camera, centred later) around the most visible fruit."""
    from fruitpack.grasping.network_sampling import LOCAL_RADIUS

    R_world_cam = T_world_cam[:3, :3]  # row vectors in world @ R_world_cam: the same in the camera frame
    counts = np.bincount(fruit[fruit >= 0], minlength=1)
    order = [f for f in np.argsort(-counts) if counts[f] >= MIN_REGION_TARGET_POINTS][:REGIONS_PER_VIEW]
    out = []
    for f in order:
        centre = points[fruit == f].mean(axis=0)
        near = np.nonzero(np.linalg.norm(points - centre, axis=1) < LOCAL_RADIUS)[0]
        idx = rng.choice(near, size=REGION_POINTS, replace=len(near) < REGION_POINTS)
        out.append(
            {
                "points": points[idx].astype(np.float32),
                "fruit": fruit[idx].astype(np.int16),
                "target": np.int16(f),
                "contact": lab["contact"][idx],
                "approach": (lab["approach"][idx] @ R_world_cam).astype(np.float16),
                "baseline": (lab["baseline"][idx] @ R_world_cam).astype(np.float16),
                "width": lab["width"][idx].astype(np.float16),
            }
        )
    return out


def _jittered_eye(rng: np.random.Generator):
    from fruitpack.workcell import crate

    lo, hi = crate().inner_bounds()
    centre = (lo + hi) / 2
    eye = centre + [rng.uniform(-0.08, 0.08), rng.uniform(-0.06, 0.06), rng.uniform(0.40, 0.62)]
    return eye, centre + [rng.uniform(-0.04, 0.04), rng.uniform(-0.03, 0.03), 0.0]


def generate_scene(seed: int, trials: int = TRIALS_PER_SCENE):
    """Samples of one scene and the outcomes of its verification trials."""
    from fruitpack import _core
    from fruitpack.evaluation.grasp_labels import label_scene
    from fruitpack.sim.world import SimWorld

    rng = np.random.default_rng(seed)
    count = int(rng.integers(COUNT_RANGE[0], COUNT_RANGE[1] + 1))
    world = SimWorld.build(scene_kind(seed), count, seed, robot="free_hand")
    try:
        world.settle()
        labels = label_scene(world, rng)
        samples = []
        registration = _core.CloudRegistration()
        for v in range(VIEWS):
            if v:  # the first view is the pipeline's own top view
                world.set_view_camera(*_jittered_eye(rng))
            frame = world.render("top_view")
            points, _ = registration.process(frame.depth, frame.intrinsics.K)
            points = np.asarray(points, np.float64)
            if len(points) < 100:
                continue
            fruit = point_fruit(points, frame.instances, frame.intrinsics.K)
            T = frame.camera_pose
            world_pts = points @ T[:3, :3].T + T[:3, 3]
            samples += regions_of_view(points, fruit, point_labels(world_pts, labels), T, rng)
        outcomes = verify_labels(world, labels, rng, trials)
        return (
            samples,
            outcomes,
            {
                "seed": seed,
                "kind": scene_kind(seed),
                "count": count,
                "candidates": int(len(labels.poses)),
                "positives": int(labels.positive.sum()),
            },
        )
    finally:
        world.close()


def _save(path: Path, samples: list[dict[str, np.ndarray]]):
    keys = samples[0].keys()
    np.savez_compressed(path, **{k: np.stack([s[k] for s in samples]) for k in keys})


def _generate_range(job) -> dict:
    """One worker: scenes first .. first + n - 1 into shards named by `tag`."""
    first, n, out, tag, budget_s, trials, position = job
    out = Path(out)
    t0 = time.time()
    pending, shard, outcomes, scene_info = [], 0, [], []
    progress = tqdm(range(first, first + n), desc=f"gen-grasp-data {tag}", file=sys.stderr, position=position)
    for s in progress:
        samples, trial_outcomes, info = generate_scene(s, trials)
        pending += samples
        outcomes += trial_outcomes
        scene_info.append(info)
        progress.set_postfix(positives=info["positives"], precision=f"{np.mean(outcomes):.2f}" if outcomes else "-")
        if len(scene_info) % 25 == 0 and pending:
            _save(out / f"shard_{tag}_{shard:03d}.npz", pending)
            shard, pending = shard + 1, []
        if time.time() - t0 > budget_s:
            print(f"gen-grasp-data {tag}: time budget reached after {len(scene_info)} scenes", file=sys.stderr)
            break
    if pending:
        _save(out / f"shard_{tag}_{shard:03d}.npz", pending)
    return {"scenes": scene_info, "outcomes": outcomes}


def generate(
    scenes: int, seed: int, out: Path, workers: int = 2, budget_s: float = float("inf"), trials: int = TRIALS_PER_SCENE
) -> dict:
    """`scenes` scenes from `seed` on, split over `workers` spawned processes (each renders
    with its own GL context), stopping at `budget_s` of wall time."""
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    if seed < GRASP_SEED_START:
        raise ValueError(
            f"grasp training data uses seeds from {GRASP_SEED_START} up (got {seed}); "
            "seeds below 1,000,000 are kept for tests and evaluation"
        )
    if scenes < 1 or workers < 1:
        raise ValueError("scenes and workers must be at least 1")
    out.mkdir(parents=True, exist_ok=True)
    for old in out.glob("shard_*.npz"):
        old.unlink()
    t0 = time.time()
    workers = min(workers, scenes)
    per = -(-scenes // workers)
    jobs = [
        (seed + k * per, min(per, scenes - k * per), str(out), f"w{k}", budget_s, trials, k)
        for k in range(workers)
        if scenes - k * per > 0
    ]
    if len(jobs) == 1:
        results = [_generate_range(jobs[0])]
    else:
        with ProcessPoolExecutor(max_workers=len(jobs), mp_context=multiprocessing.get_context("spawn")) as pool:
            results = list(pool.map(_generate_range, jobs))
    scene_info = [i for r in results for i in r["scenes"]]
    outcomes = [o for r in results for o in r["outcomes"]]
    summary = {
        "scenes": len(scene_info),
        "seed": seed,
        "workers": len(jobs),
        "wall_s": round(time.time() - t0, 1),
        "samples": int(sum(np.load(p)["target"].shape[0] for p in sorted(out.glob("shard_*.npz")))),
        "kinds": {k: sum(i["kind"] == k for i in scene_info) for k in FRUIT_KINDS},
        "mean_positives_per_scene": float(np.mean([i["positives"] for i in scene_info])),
        "mean_candidates_per_scene": float(np.mean([i["candidates"] for i in scene_info])),
        "trials": len(outcomes),
        "label_precision": float(np.mean(outcomes)) if outcomes else None,
        "label_radius_m": LABEL_RADIUS,
        "views_per_scene": VIEWS,
        "regions_per_view": REGIONS_PER_VIEW,
    }
    (out / "summary.json").write_text(json.dumps(summary, indent=1) + "\n")
    (out / "scenes.jsonl").write_text(
        "".join(json.dumps(i) + "\n" for i in sorted(scene_info, key=lambda i: i["seed"]))
    )
    return summary
