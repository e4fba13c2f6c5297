"""Where each fruit of a simulated scene is, as the evaluation's truth (never the pipeline's
input): in the gripper, the crate, a tray cell, the reject bin, on the table or the floor; with
its damage and, for a graded kind, its grade and whether it lies best side up."""

from __future__ import annotations

from collections.abc import Collection, Sequence

import numpy as np

from fruitpack.sim.defects import graded_truth
from fruitpack.sim.runner_records import FruitTruth
from fruitpack.workcell import crate, in_reject_bin, reject_bin_bounds, tray

ABOVE_CRATE = 0.05  # m over the crate's rim a fruit still counts as in the crate


def fruit_truth(world, held: Collection[int], damage: Sequence) -> list[FruitTruth]:
    """Every fruit of `world` (a SimWorld) now; held: the indices of the fruit the fingers hold,
    damage: each fruit's record (DamageRecorder.snapshot)."""
    pos, quat = world.fruit_positions(), world.fruit_quats()
    lo, hi = crate().inner_bounds()
    in_crate = world.in_crate_frame(pos)
    t = tray() if world.cell is None else world.cell.true_tray()
    T_inv = np.linalg.inv(t.pose())
    half = t.size_xy / 2
    bin_ = reject_bin_bounds()
    held = set(held)
    out = []
    for i, f in enumerate(world.scene.fruits):
        p = pos[i]
        cell = None
        local = T_inv[:3, :3] @ p + T_inv[:3, 3]
        if i in held:
            loc = "gripper"
        elif np.all(in_crate[i, :2] >= lo[:2]) and np.all(in_crate[i, :2] <= hi[:2]) and p[2] < hi[2] + ABOVE_CRATE:
            loc = "crate"
        elif abs(local[0]) < half[0] and abs(local[1]) < half[1] and local[2] < 0.1:
            loc = "tray"
            col = int(np.clip(np.floor(local[0] / t.pitch + t.cols / 2), 0, t.cols - 1))
            row = int(np.clip(np.floor(local[1] / t.pitch + t.rows / 2), 0, t.rows - 1))
            cell = (row, col)
        elif in_reject_bin(p, bin_):
            loc = "reject"
        elif p[2] < 0.05:
            loc = "floor" if p[2] < -0.01 else "table"
        else:
            loc = "other"
        graded = graded_truth(f, quat[i]) or {}
        out.append(
            FruitTruth(
                f.id,
                f.kind,
                p.copy(),
                quat[i].copy(),
                loc,
                cell,
                damage[i],
                graded.get("grade", ""),
                bool(f.defects),
                bool(graded.get("best_side_up", False)),
            )
        )
    return out
