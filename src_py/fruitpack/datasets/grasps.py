"""`fruitpack gen-grasp-data`: training data for the grasp network from settled crate scenes.

Per scene (field realism by default: the irregular fruit shapes, the drawn light and the
L515's artefacts the pipeline will see, in the current crate): analytic antipodal labels on
the true fruit shapes (`evaluation.grasp_labels`, stem-aware on bananas, the arm's reach
checked); VIEWS partial clouds rendered with the sensor model, the pipeline's top view and
jittered ones, registered by the C++ CloudRegistration as the pipeline does; and FUSED clouds,
the top view merged in world with one next-best-view candidate's view as the loop's
cloud_fusion merges them, seen from that second view. Each observed point within LABEL_RADIUS
of a positive grasp's contact takes that grasp's approach, baseline and width
(Contact-GraspNet's mapping, thesis figure 2.3). Each sample is the local region of one
visible fruit (the network's input), so a cloud gives up to REGIONS_PER_VIEW samples. A third
of the scenes are bananas, every other of them dropped in a heap (touching, overlapping).

Work goes in blocks of BLOCK scenes, each written whole to its own shard (resumable: a block
whose shard exists is done) by a pool of worker processes. The held-out split is fixed by seed
before any training: every HELD_OUT_EVERY-th block (grasp_shards; split.json says which).

Label precision: TRIALS_PER_SCENE positives of each scene are tried with the free-floating hand
in MuJoCo (the same trial as eval-grasps) from the settled state; the share that holds is the
labels' measured precision, written to summary.json."""

from __future__ import annotations

import json
import os
import sys
import time
from pathlib import Path

import mujoco
import numpy as np
from scipy.spatial import cKDTree
from tqdm import tqdm

from fruitpack.datasets import GRASP_SEED_START
from fruitpack.datasets import grasp_shards as shards

LABEL_RADIUS = 0.005  # m
VIEWS = 4  # the top view and 3 jittered
FUSED = 2  # fused clouds a scene: the top view with a next-best-view candidate's view
REGIONS_PER_VIEW = 4
REGION_POINTS = 4096  # stored per sample; training draws NUM_POINTS of them
MIN_REGION_TARGET_POINTS = 150
TRIALS_PER_SCENE = 2
COUNT_RANGE = (8, 16)
BANANA_COUNT_RANGE = (4, 10)  # bananas in a crate: a bunch's worth, not 16
FRUIT_RADIUS_POINTS = 0.006  # m: a fused point belongs to the fruit whose true surface is this near
# Bananas are the weak kind: a third of the scenes; apples, the evaluation's fruit, a sixth.
KIND_CYCLE = ("apple", "banana", "orange", "lemon", "peach", "banana")


def scene_kind(seed: int) -> str:
    return KIND_CYCLE[seed % len(KIND_CYCLE)]


def scene_layout(seed: int) -> str:
    """Every other banana scene is a heap (sim.scene layout "heap"); the rest drop anywhere."""
    return "heap" if scene_kind(seed) == "banana" and (seed // len(KIND_CYCLE)) % 2 else "random"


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


def _render_cloud(world, registration, rng):
    """The top_view camera's frame as the pipeline sees it: (points in the camera frame, frame)."""
    frame = world.render("top_view", rng=rng)
    points, _ = registration.process(frame.depth, frame.intrinsics.K)
    return np.asarray(points, np.float64), frame


def generate_scene(seed: int, trials: int = TRIALS_PER_SCENE, realism: str = "field", reach: bool = True):
    """Samples of one scene (dicts, with `fused` saying whether a region is from a fused
    cloud) and the outcomes of its verification trials."""
    from fruitpack import _core
    from fruitpack.evaluation.grasp_labels import Reach, label_scene, surface_points
    from fruitpack.nbv import load_nbv_settings
    from fruitpack.nbv.fusion import CloudFusion
    from fruitpack.sim.world import SimWorld

    rng = np.random.default_rng(seed)
    kind = scene_kind(seed)
    lo_n, hi_n = BANANA_COUNT_RANGE if kind == "banana" else COUNT_RANGE
    count = int(rng.integers(lo_n, hi_n + 1))
    layout = scene_layout(seed)
    world = SimWorld.build(kind, count, seed, layout=layout, realism=realism, robot="free_hand")
    try:
        world.settle()
        labels = label_scene(world, rng, reach=Reach() if reach else None)
        registration = _core.CloudRegistration()
        samples = []
        top = None
        top_eye = world.model.cam_pos[mujoco.mj_name2id(world.model, mujoco.mjtObj.mjOBJ_CAMERA, "top_view")].copy()
        top_quat = world.model.cam_quat[mujoco.mj_name2id(world.model, mujoco.mjtObj.mjOBJ_CAMERA, "top_view")].copy()

        def add(points, fruit, T, fused):
            world_pts = points @ T[:3, :3].T + T[:3, 3]
            for r in regions_of_view(points, fruit, point_labels(world_pts, labels), T, rng):
                r["fused"] = np.bool_(fused)
                samples.append(r)

        for v in range(VIEWS):
            if v:  # the first view is the pipeline's own top view
                world.set_view_camera(*_jittered_eye(rng))
            points, frame = _render_cloud(world, registration, rng)
            if len(points) < 100:
                continue
            if v == 0:
                top = (points, frame)
            add(points, point_fruit(points, frame.instances, frame.intrinsics.K), frame.camera_pose, False)
        # Fused: the top view and a next-best-view candidate's, merged in world as cloud_fusion
        # does, in the second view's camera frame; each point's fruit from the true surfaces.
        settings = load_nbv_settings()
        candidates = [c for c in settings.views() if c.name != settings.initial_view]
        if top is not None and candidates:
            surface, owner = surface_points(world)
            tree = cKDTree(surface)
            for c in rng.choice(len(candidates), size=min(FUSED, len(candidates)), replace=False):
                pose = candidates[int(c)].pose
                world.set_view_camera(pose[:3, 3], pose[:3, 3] + pose[:3, 2])
                points, frame = _render_cloud(world, registration, rng)
                if len(points) < 100:
                    continue
                fusion = CloudFusion(settings.fusion_voxel, settings.fusion_history, *settings.fusion_outliers)
                for pts, fr in (top, (points, frame)):
                    T = fr.camera_pose
                    fusion.add(pts @ T[:3, :3].T + T[:3, 3])
                fused_world, _ = fusion.fused()
                dist, j = tree.query(fused_world, distance_upper_bound=FRUIT_RADIUS_POINTS)
                fruit = np.where(np.isfinite(dist), owner[np.minimum(j, len(owner) - 1)], -1).astype(np.int32)
                T = frame.camera_pose
                add((fused_world - T[:3, 3]) @ T[:3, :3], fruit, T, True)
        cid = mujoco.mj_name2id(world.model, mujoco.mjtObj.mjOBJ_CAMERA, "top_view")
        world.model.cam_pos[cid], world.model.cam_quat[cid] = top_eye, top_quat
        outcomes = verify_labels(world, labels, rng, trials)
        return (
            samples,
            outcomes,
            {
                "seed": seed,
                "kind": kind,
                "layout": layout,
                "realism": realism,
                "count": count,
                "candidates": int(len(labels.poses)),
                "positives": int(labels.positive.sum()),
                "unreachable": labels.unreachable,
                "regions": len(samples),
                "fused_regions": int(sum(bool(r["fused"]) for r in samples)),
            },
        )
    finally:
        world.close()


def _generate_block(job) -> dict:
    """One worker's block: its scenes into shard_<block>.npz, their records into
    shard_<block>.json (the mark that the block is done)."""
    block, seeds, out, trials, realism, reach, held = job
    samples, outcomes, scenes = [], [], []
    t0 = time.time()
    for s in seeds:
        scene_samples, trial_outcomes, info = generate_scene(s, trials, realism, reach)
        samples += scene_samples
        outcomes += trial_outcomes
        scenes.append(info)
    if samples:
        shards.save_shard(shards.shard_path(out, block), samples)
    record = {
        "block": block,
        "seeds": [seeds[0], seeds[-1]],
        "held_out": held,
        "samples": len(samples),
        "outcomes": outcomes,
        "scenes": scenes,
        "wall_s": round(time.time() - t0, 1),
    }
    tmp = shards.shard_path(out, block).with_suffix(".json.tmp")
    tmp.write_text(json.dumps(record) + "\n")
    os.replace(tmp, shards.shard_path(out, block).with_suffix(".json"))
    return record


def generate(
    scenes: int,
    seed: int,
    out: Path,
    workers: int = 2,
    budget_s: float = float("inf"),
    trials: int = TRIALS_PER_SCENE,
    realism: str = "field",
    reach: bool = True,
    resume: bool = True,
    progress: bool = True,
) -> dict:
    """`scenes` scenes from `seed` on, in blocks of BLOCK (grasp_shards) over `workers` spawned processes (each
    renders with its own GL context); no new block starts after `budget_s` of wall time. With
    resume, blocks already written are kept and skipped; without, the folder is emptied first."""
    import multiprocessing
    from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait

    from fruitpack.sim.realism import check_realism

    if seed < GRASP_SEED_START:
        raise ValueError(
            f"grasp training data uses seeds from {GRASP_SEED_START} up (got {seed}); "
            "seeds below 1,000,000 are kept for tests and evaluation"
        )
    if scenes < 1 or workers < 1:
        raise ValueError("scenes and workers must be at least 1")
    check_realism(realism)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    if not resume:
        for old in list(out.glob("shard_*")) + list(out.glob("*.json")) + list(out.glob("*.jsonl")):
            old.unlink()
    wanted = range(seed, seed + scenes)
    blocks = sorted({shards.block_of(s) for s in wanted})
    done = shards.done_blocks(out)
    for b in blocks:  # a block written for other seeds (another range) is redone
        if b in done and done[b]["seeds"] != [
            max(shards.block_seeds(b)[0], seed),
            min(shards.block_seeds(b)[-1], wanted[-1]),
        ]:
            del done[b]
    todo = [b for b in blocks if b not in done]
    (out / "split.json").write_text(
        json.dumps(
            {
                "rule": f"every {shards.HELD_OUT_EVERY}th block of {shards.BLOCK} scenes from seed {GRASP_SEED_START} is held out",
                "held_out_blocks": [b for b in blocks if shards.held_out_block(b)],
            },
            indent=1,
        )
        + "\n"
    )
    t0 = time.time()
    jobs = [
        (
            b,
            [s for s in shards.block_seeds(b) if s in wanted],
            str(out),
            trials,
            realism,
            reach,
            shards.held_out_block(b),
        )
        for b in todo
    ]
    bar = tqdm(
        total=len(wanted),
        initial=sum(len(r["scenes"]) for r in done.values()) if done else 0,
        desc="gen-grasp-data",
        unit="scene",
        file=sys.stderr,
        disable=not progress,
    )
    results = dict(done)
    pending = list(jobs)
    with ProcessPoolExecutor(
        max_workers=min(workers, max(len(jobs), 1)), mp_context=multiprocessing.get_context("spawn")
    ) as pool:
        running = set()
        while pending or running:
            while pending and len(running) < workers and time.time() - t0 < budget_s:
                running.add(pool.submit(_generate_block, pending.pop(0)))
            if not running:
                break  # the budget is spent: what is not started stays for a resume
            finished, running = wait(running, return_when=FIRST_COMPLETED)
            for fut in finished:
                record = fut.result()
                results[record["block"]] = record
                bar.update(len(record["scenes"]))
                outcomes = [o for r in results.values() for o in r["outcomes"]]
                bar.set_postfix(
                    regions=sum(r["samples"] for r in results.values()),
                    precision=f"{np.mean(outcomes):.2f}" if outcomes else "-",
                )
    bar.close()
    if pending:
        print(f"gen-grasp-data: time budget reached, {len(pending)} blocks left for --resume", file=sys.stderr)
    made = {"label_radius_m": LABEL_RADIUS, "views_per_scene": VIEWS, "fused_per_scene": FUSED}
    made["regions_per_view"] = REGIONS_PER_VIEW
    return shards.write_summary(out, seed, scenes, workers, time.time() - t0, realism, reach, made)
