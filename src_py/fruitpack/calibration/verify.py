"""The check after a calibration: the tray cells the grid detector places in world (through the
published hand-eye transform), seen from the grid view, against workcell.yaml's tray. In the
simulation that is the truth; on a real cell it holds as well as the tray's position was
measured. The motion and the frames through ROS: fruitpack_ros.calibration."""

from __future__ import annotations

import numpy as np

from fruitpack.robot.transforms import rotation_angle_between
from fruitpack.workcell import tray


def cell_errors(cells_world, t=None) -> dict:
    """Each cell pose (4x4, world) against the nearest fruit cell of the tray: mm and degrees."""
    t = t or tray()
    truth = np.array([t.cell_center_world(r, c) for r, c in t.fruit_cells()])
    R = t.pose()[:3, :3]
    mm, deg = [], []
    for T in cells_world:
        mm.append(float(np.min(np.linalg.norm(truth - T[:3, 3], axis=1)) * 1e3))
        deg.append(float(np.degrees(rotation_angle_between(T[:3, :3], R))))
    if not mm:
        raise ValueError("no cells to compare")
    return {"cells": len(mm), "mean_mm": float(np.mean(mm)), "max_mm": float(np.max(mm)), "max_deg": float(np.max(deg))}
