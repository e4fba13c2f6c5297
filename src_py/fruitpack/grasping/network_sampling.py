"""The grasp network's shape and its PointNet++ sampling and grouping, without torch.

The network (fruitpack.grasping.network) is a graph of gathers and 1x1 convolutions once the
indices are known: which points each set abstraction keeps as centres (farthest point
sampling), which points each centre groups (ball query), and which three coarse points each
feature propagation interpolates from. Those indices are computed here by the C++ core and fed
to the ONNX graph as inputs; the PyTorch model computes the same with its own torch code when it
trains. One source for the layer sizes, both sides read ARCH."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

NUM_POINTS = 2048  # points of a local region the network sees
LOCAL_RADIUS = 0.12  # m around the target's centroid
WIDTH_EDGES = np.linspace(0.0, 0.08, 11, dtype=np.float32)  # width bin edges; centres are the predictions


@dataclass(frozen=True)
class SetAbstractionShape:
    centres: int  # points kept
    radius: float  # m, of the ball each centre groups
    group: int  # points a centre groups
    mlp: tuple[int, ...]  # channels of its shared MLP


ARCH = (
    SetAbstractionShape(512, 0.02, 32, (32, 32, 64)),
    SetAbstractionShape(128, 0.04, 32, (64, 64, 128)),
    SetAbstractionShape(32, 0.08, 32, (128, 128, 256)),
)

# The graph's index inputs, in its argument order after xyz: per set abstraction its centres
# (B, S) and groups (B, S, k) into that layer's input points; per feature propagation (coarsest
# first) the 3 nearest coarse points (B, N, 3) of each fine point and their weights.
INDEX_INPUTS = (
    "sa1_centres",
    "sa1_groups",
    "sa2_centres",
    "sa2_groups",
    "sa3_centres",
    "sa3_groups",
    "fp3_index",
    "fp3_weight",
    "fp2_index",
    "fp2_weight",
    "fp1_index",
    "fp1_weight",
)
OUTPUTS = ("contact_logit", "approach", "baseline", "width_logits")


def width_centres() -> np.ndarray:
    return (WIDTH_EDGES[1:] + WIDTH_EDGES[:-1]) / 2


def sample_one(xyz: np.ndarray) -> dict[str, np.ndarray]:
    """One region (N, 3) -> the graph's index inputs for it (unbatched)."""
    from fruitpack import _core

    levels = [np.ascontiguousarray(xyz, np.float32)]
    out: dict[str, np.ndarray] = {}
    for i, sa in enumerate(ARCH, start=1):
        points = levels[-1]
        centres = _core.farthest_point_sample(points, sa.centres)
        kept = np.ascontiguousarray(points[centres])
        out[f"sa{i}_centres"] = centres
        out[f"sa{i}_groups"] = _core.ball_query(points, kept, sa.radius, sa.group)
        levels.append(kept)
    # feature propagation: level i+1 (coarse) back onto level i (fine), the coarsest first
    for i in range(len(ARCH), 0, -1):
        index, weight = _core.nearest_three(levels[i - 1], levels[i])
        out[f"fp{i}_index"], out[f"fp{i}_weight"] = index, weight
    return out


def sample(xyz: np.ndarray) -> dict[str, np.ndarray]:
    """Regions (B, N, 3) -> the graph's index inputs, batched (B, ...). Regions are sampled on
    parallel threads (the core releases the GIL), one a core."""
    xyz = np.asarray(xyz, np.float32)
    if xyz.ndim != 3 or xyz.shape[2] != 3:
        raise ValueError(f"regions must be (B, N, 3), not {xyz.shape}")
    if len(xyz) > 1:
        per = list(_pool().map(sample_one, xyz))
    else:
        per = [sample_one(x) for x in xyz]
    return {k: np.stack([p[k] for p in per]) for k in INDEX_INPUTS}


_POOL = None


def _pool():
    global _POOL
    if _POOL is None:
        import os
        from concurrent.futures import ThreadPoolExecutor

        _POOL = ThreadPoolExecutor(
            max_workers=max(1, len(os.sched_getaffinity(0))), thread_name_prefix="grasp-sampling"
        )
    return _POOL


def local_region(
    points: np.ndarray, target: np.ndarray, rng: np.random.Generator, n: int = NUM_POINTS
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The target's local region as the network's input: indices into `points` (n, with
    repeats when fewer), the centred coordinates and the centre."""
    centre = points[target].mean(axis=0)
    near = np.nonzero(np.linalg.norm(points - centre, axis=1) < LOCAL_RADIUS)[0]
    idx = rng.choice(near, size=n, replace=len(near) < n)
    mean = points[idx].mean(axis=0)
    return idx, (points[idx] - mean).astype(np.float32), mean


def predictions_to_grasps(xyz: np.ndarray, mean: np.ndarray, logit, a, b, wlog):
    """Per-point predictions (one cloud, NumPy) -> (poses (N, 4, 4) in the input's frame,
    widths, scores). A contact p, baseline b, width w give the TCP p + (w / 2) b (SPEC)."""
    from fruitpack.grasping.candidates import frame_from_axes

    score = 1.0 / (1.0 + np.exp(-np.asarray(logit, np.float64)))
    w = width_centres()[np.asarray(wlog).argmax(-1)]
    a, b = np.asarray(a), np.asarray(b)
    contact = xyz + mean
    tcp = contact + (w / 2)[:, None] * b
    return frame_from_axes(a, b, tcp), w, score.astype(np.float32)
