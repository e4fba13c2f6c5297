"""Pictures of grasp candidates: the gripper as line segments (for rviz markers and PNGs) and
a PNG preview of the cloud with the best candidates (the `show_grasp` option, thesis A.3)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from fruitpack.grasping.candidates import GraspSet


def gripper_segments(T: np.ndarray, width: float) -> list[tuple[np.ndarray, np.ndarray]]:
    """The gripper's outline in the pose's frame of reference: palm bar, two fingers and the
    stem back along the approach (to the flange), from the scorer's boxes."""
    from fruitpack import _core
    from fruitpack.grasping.scoring import gripper_geometry

    boxes = _core.gripper_boxes(gripper_geometry(), width)
    tip = boxes.closing.center[2] + boxes.closing.size[2] / 2
    base = boxes.fingers[0].center[2] - boxes.fingers[0].size[2] / 2
    half = boxes.closing.size[1] / 2
    stem = boxes.body[0].center[2] - boxes.body[0].size[2] / 2
    local = [
        ((0, -half, base), (0, half, base)),
        ((0, half, base), (0, half, tip)),
        ((0, -half, base), (0, -half, tip)),
        ((0, 0, base), (0, 0, stem)),
    ]
    R, t = T[:3, :3], T[:3, 3]
    return [(R @ np.array(a, float) + t, R @ np.array(b, float) + t) for a, b in local]


def score_colour(score: float, best: float) -> tuple[float, float, float]:
    """Red (worst) to green (best)."""
    s = 0.0 if best <= 0 else float(np.clip(score / best, 0.0, 1.0))
    return (1.0 - s, s, 0.1)


def write_preview(
    path: Path, points: np.ndarray, target: np.ndarray, grasps: GraspSet, top: int = 10, max_points: int = 6000
) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(0)
    keep = rng.choice(len(points), size=min(max_points, len(points)), replace=False) if len(points) else []
    fig = plt.figure(figsize=(7, 6))
    ax = fig.add_subplot(projection="3d")
    if len(keep):
        p, t = points[keep], np.asarray(target, bool)[keep]
        ax.scatter(p[~t, 0], p[~t, 1], p[~t, 2], s=1, c="0.6")
        ax.scatter(p[t, 0], p[t, 1], p[t, 2], s=2, c="tab:red")
    best = float(grasps.scores[:1].max(initial=0.0))
    for k in reversed(range(min(top, len(grasps)))):
        colour = score_colour(grasps.scores[k], best)
        for a, b in gripper_segments(grasps.poses[k], grasps.widths[k]):
            ax.plot(*np.stack([a, b]).T, color=colour, lw=2.5 if k == 0 else 1.0)
    if len(grasps):
        c = grasps.poses[0, :3, 3]
        r = 0.12
        ax.set_xlim(c[0] - r, c[0] + r), ax.set_ylim(c[1] - r, c[1] + r), ax.set_zlim(c[2] - r, c[2] + r)
    ax.view_init(elev=-60, azim=-90)  # looking roughly along the camera's +z
    ax.set_title(f"{len(grasps)} candidates; best {best:.2f} (thick)")
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path
