"""Volumetric gains of the literature on an occupancy grid of the target's surroundings.

The grid covers the box of the target's points padded by `region_margin`, at the cloud's voxel
size. Every voxel starts unknown. Each view's cloud (world frame, with the pose of the camera
that took it) is splatted into a depth image of that camera, and every voxel in its field of
view is updated as a projective TSDF or OctoMap update would: a voxel within one voxel of the
measured depth at its pixel is a hit, one nearer than that is a miss (the camera saw through
it), one behind it or at a pixel without a measurement learns nothing. Hits and misses add
OctoMap's log-odds (+0.85, -0.41); a voxel is occupied when its sum is positive.

A candidate view casts a ray through every `ray_stride`-th pixel (at `image_scale`) of the
region's projected box and marches it through the grid at half a voxel:
- `unknown_voxels` (Isler et al. 2016's occlusion-aware volumetric information; active_grasp
  counts the same voxels of the target's box, unweighted): over the unknown voxels a ray
  crosses, the probability the ray gets there, each unknown voxel before it stopping it with
  `unknown_occupancy` (0.5) and an occupied one for certain.
- `rear_voxels` (Isler et al.'s rear-side voxels): the rays whose first voxel that is not free
  is unknown and next to an occupied one, i.e. the hidden back of a surface already seen.
The sum is taken over the image's w * h ("image", the thesis's form) or over the rays that
enter the region ("box", a share of the view's rays).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from fruitpack.nbv.gain import NEAR, VOXEL_METHODS, GainSettings, ViewGains, _half_sides, _square_pixels, scaled_camera

LOG_ODDS_HIT, LOG_ODDS_MISS = 0.85, -0.41  # OctoMap's defaults (hit 0.7, miss 0.4)
UNKNOWN, FREE, OCCUPIED = 0, 1, 2


@dataclass(frozen=True)
class ViewCloud:
    points: np.ndarray  # (N, 3) in world
    T_world_cam: np.ndarray  # the camera that took it


@dataclass
class OccupancyGrid:
    lo: np.ndarray  # (3,) world corner of voxel (0, 0, 0)
    voxel: float
    state: np.ndarray  # (nx, ny, nz) UNKNOWN | FREE | OCCUPIED

    @property
    def hi(self) -> np.ndarray:
        return self.lo + self.voxel * np.array(self.state.shape)

    def centres(self) -> np.ndarray:
        idx = np.indices(self.state.shape).reshape(3, -1).T
        return self.lo + (idx + 0.5) * self.voxel

    def rear(self) -> np.ndarray:
        """Unknown voxels with an occupied 6-neighbour."""
        occ = self.state == OCCUPIED
        near = np.zeros_like(occ)
        for axis in range(3):
            for shift in (1, -1):
                rolled = np.roll(occ, shift, axis=axis)
                edge = [slice(None)] * 3
                edge[axis] = 0 if shift == 1 else -1
                rolled[tuple(edge)] = False  # no wrap-around
                near |= rolled
        return near & (self.state == UNKNOWN)


def region(target_points: np.ndarray, margin: float, voxel: float):
    """(lo, shape) of the grid about the target's points."""
    lo = target_points.min(axis=0) - margin
    hi = target_points.max(axis=0) + margin
    return lo, np.maximum(np.ceil((hi - lo) / voxel).astype(int), 1)


def depth_image(points_cam: np.ndarray, Ks: np.ndarray, w: int, h: int, point_size: float) -> np.ndarray:
    """(h, w) nearest depth at each pixel of the points (camera frame) splatted as squares of
    their footprint; inf where none lands."""
    z = points_cam[:, 2]
    front = z > NEAR
    pc, z = points_cam[front], z[front]
    depth = np.full(w * h, np.inf)
    if len(z) == 0:
        return depth.reshape(h, w)
    u = np.rint(Ks[0, 0] * pc[:, 0] / z + Ks[0, 2]).astype(np.int64)
    v = np.rint(Ks[1, 1] * pc[:, 1] / z + Ks[1, 2]).astype(np.int64)
    pix, src = _square_pixels(u, v, _half_sides(point_size * Ks[0, 0], z), w, h)
    np.minimum.at(depth, pix, z[src])
    return depth.reshape(h, w)


def integrate(
    clouds: Sequence[ViewCloud], target_points: np.ndarray, K, width: int, height: int, s: GainSettings
) -> OccupancyGrid:
    """The occupancy grid about the target from the views' clouds."""
    voxel = s.point_size
    lo, shape = region(target_points, s.region_margin, voxel)
    grid = OccupancyGrid(lo, voxel, np.zeros(tuple(shape), np.int8))
    centres = grid.centres()
    log_odds = np.zeros(len(centres))
    observed = np.zeros(len(centres), bool)
    Ks, w, h = scaled_camera(K, width, height, s.image_scale)
    for cloud in clouds:
        T = np.asarray(cloud.T_world_cam, float)
        R, t = T[:3, :3], T[:3, 3]
        depth = depth_image((np.asarray(cloud.points, float) - t) @ R, Ks, w, h, s.point_size)
        c = (centres - t) @ R
        z = c[:, 2]
        ok = z > NEAR
        zs = np.where(ok, z, 1.0)
        u = np.rint(Ks[0, 0] * c[:, 0] / zs + Ks[0, 2]).astype(np.int64)
        v = np.rint(Ks[1, 1] * c[:, 1] / zs + Ks[1, 2]).astype(np.int64)
        ok &= (u >= 0) & (u < w) & (v >= 0) & (v < h)
        d = np.full(len(z), np.inf)
        d[ok] = depth[v[ok], u[ok]]
        ok &= np.isfinite(d)
        hit = ok & (np.abs(z - d) <= voxel)
        miss = ok & (z < d - voxel)
        log_odds += LOG_ODDS_HIT * hit + LOG_ODDS_MISS * miss
        observed |= hit | miss
    state = np.where(~observed, UNKNOWN, np.where(log_odds > 0, OCCUPIED, FREE)).astype(np.int8)
    grid.state = state.reshape(grid.state.shape)
    return grid


def _box_rays(grid: OccupancyGrid, T: np.ndarray, Ks: np.ndarray, w: int, h: int, stride: int):
    """(origin, unit directions (M, 3) in world, box x0 y0 x1 y1) of the rays through every
    `stride`-th pixel of the grid's projected box; no rays when the box is out of view."""
    corners = np.array([[x, y, z] for x in (0, 1) for y in (0, 1) for z in (0, 1)], float)
    corners = grid.lo + corners * (grid.hi - grid.lo)
    R, t = T[:3, :3], T[:3, 3]
    c = (corners - t) @ R
    front = c[:, 2] > NEAR
    empty = (t, np.zeros((0, 3)), np.zeros(4, int))
    if not front.any():
        return empty
    u = Ks[0, 0] * c[front, 0] / c[front, 2] + Ks[0, 2]
    v = Ks[1, 1] * c[front, 1] / c[front, 2] + Ks[1, 2]
    if front.all():
        x0, x1 = max(int(np.floor(u.min())), 0), min(int(np.ceil(u.max())) + 1, w)
        y0, y1 = max(int(np.floor(v.min())), 0), min(int(np.ceil(v.max())) + 1, h)
    else:  # the camera is inside the box's depth range: every pixel may see it
        x0, y0, x1, y1 = 0, 0, w, h
    if x0 >= x1 or y0 >= y1:
        return empty
    us, vs = np.meshgrid(np.arange(x0, x1, stride), np.arange(y0, y1, stride))
    d = np.column_stack([(us.ravel() - Ks[0, 2]) / Ks[0, 0], (vs.ravel() - Ks[1, 2]) / Ks[1, 1], np.ones(us.size)])
    d = d @ R.T
    return t, d / np.linalg.norm(d, axis=1, keepdims=True), np.array([x0, y0, x1, y1])


def cast(grid: OccupancyGrid, origin: np.ndarray, dirs: np.ndarray):
    """(voxel flat index (M, S), -1 past the box or repeating the sample before) of each ray's
    samples through the grid at half a voxel, and which rays enter it."""
    lo, hi = grid.lo, grid.hi
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = 1.0 / dirs
        t0, t1 = (lo - origin) * inv, (hi - origin) * inv
    t_in = np.nanmax(np.minimum(t0, t1), axis=1).clip(min=0.0)
    t_out = np.nanmin(np.maximum(t0, t1), axis=1)
    enters = t_out > t_in
    step = grid.voxel / 2
    n = int(np.ceil(np.max(t_out[enters] - t_in[enters]) / step)) if enters.any() else 0
    if n == 0:
        return np.full((len(dirs), 0), -1, np.int64), enters
    t = (t_in[:, None] + (np.arange(n) + 0.5) * step).astype(np.float32)
    inside = (t < t_out[:, None]) & enters[:, None]
    shape = grid.state.shape
    flat = np.zeros(t.shape, np.int64)
    for a in range(3):  # one axis at a time keeps the temporaries (M, S)
        i = np.floor((t * np.float32(dirs[:, a : a + 1]) + np.float32(origin[a] - lo[a])) / np.float32(grid.voxel))
        i = i.astype(np.int64)
        inside &= (i >= 0) & (i < shape[a])
        flat = flat * shape[a] + i
    flat = np.where(inside, flat, -1)
    repeat = np.zeros_like(inside)
    repeat[:, 1:] = flat[:, 1:] == flat[:, :-1]
    return np.where(repeat, -1, flat), enters


def voxel_gains(
    clouds: Sequence[ViewCloud], target_points: np.ndarray, views, K, width: int, height: int, s: GainSettings
) -> ViewGains:
    """Gain of each candidate view (views: (V, 4, 4) optical-frame poses in world) for the
    target whose points (world) are given, from the clouds of the views taken."""
    target_points = np.asarray(target_points, float).reshape(-1, 3)
    if len(target_points) == 0:
        V = len(np.asarray(views).reshape(-1, 4, 4))
        w, h = scaled_camera(np.asarray(K, float), width, height, s.image_scale)[1:]
        return ViewGains(np.zeros(V), np.zeros(V), np.zeros((V, 4), int), np.zeros(V, bool), w, h)
    return grid_gains(integrate(clouds, target_points, K, width, height, s), views, K, width, height, s)


def grid_gains(grid: OccupancyGrid, views, K, width: int, height: int, s: GainSettings) -> ViewGains:
    """Gain of each candidate view on the occupancy grid."""
    if s.method not in VOXEL_METHODS:
        raise ValueError(f"voxel gains are {VOXEL_METHODS}, not '{s.method}'")
    views = np.asarray(views, float).reshape(-1, 4, 4)
    V = len(views)
    Ks, w, h = scaled_camera(np.asarray(K, float), width, height, s.image_scale)
    gains, counted = np.zeros(V), np.zeros(V)
    boxes, visible = np.zeros((V, 4), int), np.zeros(V, bool)
    state = grid.state.ravel()
    rear = grid.rear().ravel() if s.method == "rear_voxels" else None
    for k in range(V):
        origin, dirs, box = _box_rays(grid, views[k], Ks, w, h, s.ray_stride)
        if len(dirs) == 0:
            continue
        flat, enters = cast(grid, origin, dirs)
        if not enters.any():
            continue
        visible[k], boxes[k] = True, box
        flat = flat[enters]
        valid = flat >= 0
        st = np.where(valid, state[np.maximum(flat, 0)], FREE)
        if s.method == "unknown_voxels":
            passes = np.where(st == OCCUPIED, 0.0, np.where(st == UNKNOWN, 1.0 - s.unknown_occupancy, 1.0))
            reach = np.cumprod(np.column_stack([np.ones(len(st)), passes[:, :-1]]), axis=1)
            counted[k] = float(np.sum(reach * (valid & (st == UNKNOWN))))
        else:
            stop = valid & (st != FREE)
            has = stop.any(axis=1)
            hit = flat[np.flatnonzero(has), np.argmax(stop, axis=1)[has]]
            counted[k] = float(np.sum(rear[hit]))
        # Each ray stands for stride x stride pixels of the image.
        gains[k] = counted[k] * s.ray_stride**2 / (w * h) if s.normalisation == "image" else counted[k] / enters.sum()
    return ViewGains(gains, counted, boxes, visible, w, h)
