"""The part of a camera image the segmentation model looks at: the crate (or the tray) as
projected from the workcell's geometry through the camera's pose and intrinsics.

Cropping to it lets the model's small input (416 px) see the fruit at two to three times the
resolution of the whole frame, at no extra cost. The same rule serves the training data, the
evaluation and the segmentation node, so the model always sees what it was trained on."""

from __future__ import annotations

import numpy as np

from fruitpack.workcell import crate, tray

PILE_HEIGHT = 0.03  # fruit may stand this far above the crate rim (seen from above it stays inside)
TRAY_FRUIT_HEIGHT = 0.09  # a fruit in a cell
MARGIN_SHARE = 0.08  # of the region's size, on every side
MARGIN_PX = 8
MIN_SIDE_PX = 32

Region = tuple[int, int, int, int]  # x0, y0, x1, y1 (pixels, x1 and y1 exclusive)


def _box_corners(lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    return np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])


def crate_box() -> tuple[np.ndarray, np.ndarray]:
    c = crate()
    lo, hi = c.inner_bounds()
    return lo - [c.wall, c.wall, c.floor], hi + [c.wall, c.wall, PILE_HEIGHT]


def tray_box() -> tuple[np.ndarray, np.ndarray]:
    t = tray()
    corners = np.array([[sx * t.size_xy[0] / 2, sy * t.size_xy[1] / 2, 0.0] for sx in (-1, 1) for sy in (-1, 1)])
    xy = (corners @ t.rotation().T)[:, :2] + t.center_xy
    return np.array([*xy.min(axis=0), 0.0]), np.array([*xy.max(axis=0), t.top_z + TRAY_FRUIT_HEIGHT])


def project_box(
    lo, hi, T_world_camera: np.ndarray, K: np.ndarray, width: int, height: int
) -> tuple[Region, np.ndarray] | None:
    """Pixel bounding box (with margin, clipped to the image) of a world box seen by a camera
    whose optical frame (z forward) has pose T_world_camera, and the box centre's pixel; None
    where part of the box is behind the camera or it misses the image."""
    T = np.linalg.inv(np.asarray(T_world_camera, float))
    pts = np.vstack([_box_corners(np.asarray(lo, float), np.asarray(hi, float)), (np.asarray(lo) + hi) / 2])
    pc = pts @ T[:3, :3].T + T[:3, 3]
    if np.any(pc[:, 2] <= 0.02):
        return None
    uv = (pc @ np.asarray(K, float).T)[:, :2] / pc[:, 2:3]
    (u0, v0), (u1, v1) = uv[:-1].min(axis=0), uv[:-1].max(axis=0)
    mu, mv = (u1 - u0) * MARGIN_SHARE + MARGIN_PX, (v1 - v0) * MARGIN_SHARE + MARGIN_PX
    x0, y0 = max(int(np.floor(u0 - mu)), 0), max(int(np.floor(v0 - mv)), 0)
    x1, y1 = min(int(np.ceil(u1 + mu)) + 1, width), min(int(np.ceil(v1 + mv)) + 1, height)
    if x1 - x0 < MIN_SIDE_PX or y1 - y0 < MIN_SIDE_PX:
        return None
    return (x0, y0, x1, y1), uv[-1]


def work_region(T_world_camera: np.ndarray, K: np.ndarray, width: int, height: int) -> Region | None:
    """The crate's or the tray's region, whichever has its centre nearer the image centre
    (it must be inside the image); None (segment the whole image) where neither is in view."""
    best, best_d = None, np.inf
    for lo, hi in (crate_box(), tray_box()):
        found = project_box(lo, hi, T_world_camera, K, width, height)
        if found is None:
            continue
        region, centre = found
        if not (0 <= centre[0] < width and 0 <= centre[1] < height):
            continue
        d = float(np.hypot(centre[0] - width / 2, centre[1] - height / 2))
        if d < best_d:
            best, best_d = region, d
    return best


def check_region(region, width: int, height: int) -> Region:
    """The region as ints inside the image, or ValueError saying what is wrong with it."""
    if len(region) != 4 or not np.all(np.isfinite(np.asarray(region, float))):
        raise ValueError(f"region must be 4 finite numbers x0, y0, x1, y1, got {region}")
    x0, y0, x1, y1 = (int(round(float(v))) for v in region)
    x0, y0, x1, y1 = max(x0, 0), max(y0, 0), min(x1, width), min(y1, height)
    if x1 - x0 < 2 or y1 - y0 < 2:
        raise ValueError(f"region {tuple(region)} leaves nothing of a {width} x {height} image")
    return x0, y0, x1, y1
