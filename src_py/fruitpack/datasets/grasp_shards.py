"""The grasp data's shards (fruitpack.datasets.grasps): blocks of BLOCK scenes by seed, one
compressed shard and one record per block, written whole so that a rerun resumes from the
blocks done; every HELD_OUT_EVERY-th block is held out, fixed by seed before any training."""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np

from fruitpack.datasets import GRASP_SEED_START
from fruitpack.workcell import FRUIT_KINDS

BLOCK = 10  # scenes per shard
HELD_OUT_EVERY = 20  # every 20th block is held out (5 %)


def save_shard(path: Path, samples: list[dict[str, np.ndarray]]):
    """All of a block's samples in one compressed file, written whole (a killed worker leaves
    a .tmp file, never a short shard)."""
    tmp = path.with_name(path.stem + ".tmp.npz")
    keys = samples[0].keys()
    np.savez_compressed(tmp, **{k: np.stack([s[k] for s in samples]) for k in keys})
    os.replace(tmp, path)


def block_of(seed: int) -> int:
    return (seed - GRASP_SEED_START) // BLOCK


def block_seeds(block: int) -> range:
    start = GRASP_SEED_START + block * BLOCK
    return range(start, start + BLOCK)


def shard_path(out: Path, block: int) -> Path:
    return Path(out) / f"shard_{block:05d}.npz"


def held_out_block(block: int) -> bool:
    """Every HELD_OUT_EVERY-th block (by seed: the split is fixed before any training)."""
    return block % HELD_OUT_EVERY == HELD_OUT_EVERY - 1


def done_blocks(out: Path) -> dict[int, dict]:
    """The blocks whose shard is complete: block -> its record."""
    done = {}
    for p in sorted(Path(out).glob("shard_*.json")):
        record = json.loads(p.read_text())
        done[int(record["block"])] = record
    return done


def split(out: Path) -> dict[str, list[Path]]:
    """The shards of each split: {"train": [...], "held_out": [...]}."""
    done = done_blocks(out)
    shards = {"train": [], "held_out": []}
    for block, record in sorted(done.items()):
        if record["samples"]:
            shards["held_out" if record["held_out"] else "train"].append(shard_path(out, block))
    return shards


def write_summary(
    out: Path, seed: int, scenes: int, workers: int, wall_s: float, realism: str, reach: bool, made: dict
) -> dict:
    """summary.json and scenes.jsonl over every block written so far; `made`: how the samples were
    made (label radius, views, fused clouds and regions per view)."""
    records = list(done_blocks(out).values())
    scene_info = sorted((i for r in records for i in r["scenes"]), key=lambda i: i["seed"])
    outcomes = [o for r in records for o in r["outcomes"]]
    parts = split(out)
    summary = {
        "scenes": len(scene_info),
        "scenes_requested": scenes,
        "seed": seed,
        "workers": workers,
        "realism": realism,
        "reach_checked": reach,
        "wall_s": round(wall_s, 1),
        "worker_s": round(sum(r["wall_s"] for r in records), 1),
        "samples": int(sum(r["samples"] for r in records)),
        "fused_samples": int(sum(i["fused_regions"] for i in scene_info)),
        "held_out_samples": int(sum(r["samples"] for r in records if r["held_out"])),
        "held_out_shards": [p.name for p in parts["held_out"]],
        "kinds": {k: sum(i["kind"] == k for i in scene_info) for k in FRUIT_KINDS},
        "heap_scenes": sum(i["layout"] == "heap" for i in scene_info),
        "mean_positives_per_scene": float(np.mean([i["positives"] for i in scene_info])) if scene_info else 0.0,
        "mean_candidates_per_scene": float(np.mean([i["candidates"] for i in scene_info])) if scene_info else 0.0,
        "unreachable_positives": int(sum(i["unreachable"] or 0 for i in scene_info)),
        "trials": len(outcomes),
        "label_precision": float(np.mean(outcomes)) if outcomes else None,
        **made,
    }
    (out / "summary.json").write_text(json.dumps(summary, indent=1) + "\n")
    (out / "scenes.jsonl").write_text("".join(json.dumps(i) + "\n" for i in scene_info))
    return summary
