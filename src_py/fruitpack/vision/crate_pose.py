"""Where the crate stands, from one depth cloud taken from above (issue 32: a crate refilled and
put back by hand lies a few cm and degrees from where it stood).

What a view from above shows of a crate: the tops of its four walls, a strip of the wall's
thickness at the wall's known height, and beyond each wall's outer edge nothing that high (the
table, or no depth at all where the wall hides the table from the camera). Inside, fruit may
rise to the rim or above it, so the inner edge tells little; the outer edge is clean, since no
fruit lies outside the crate. A pose of the crate's known rectangle is scored by the share of
its wall-top samples that the cloud shows at the wall's height, less the share of the band just
outside the walls that it shows that high; a coarse search over the pose's tolerance, then a
finer one about the best, gives the pose.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fruitpack.workcell import Crate

CELL = 0.002  # m: the height map's cell for a full-resolution cloud; a voxel-filtered one's is its voxel
SAMPLE = 0.001  # m: the templates' finest sample spacing (2.5 samples a cell: the score moves with the pose)
TOP_TOLERANCE = 0.008  # m: a cell this close to the wall's top height shows the wall
OUTSIDE = (0.004, 0.025)  # m beyond the outer face: the band that must show nothing that high
HIGH_BELOW_TOP = 0.03  # m: outside, a cell within this of the top counts as high
MIN_SCORE = 0.3  # a best pose scoring less did not find the crate (the pipeline's 5 mm cloud: 0.52 at least on 12 scenes; none: 0)


@dataclass(frozen=True)
class CrateFit:
    center_xy: np.ndarray  # the inner floor's centre, world x y
    yaw: float  # rad about z, from workcell.yaml's crate axes
    score: float  # wall-top share seen at the top's height less the outside band's high share
    wall_share: float
    outside_share: float

    def offset_from(self, nominal: Crate) -> tuple[float, float, float]:
        """(dx, dy in m, dyaw in deg) from workcell.yaml's crate."""
        d = self.center_xy - nominal.center_xy
        return float(d[0]), float(d[1]), float(np.degrees(self.yaw))


def _rect_band(half_inner: np.ndarray, inner_out: float, outer_out: float, step: float) -> np.ndarray:
    """Points (n, 2) of the band between the rectangle half_inner grown by inner_out and by
    outer_out, on a grid of `step`, in the crate's frame."""
    lo, hi = half_inner + inner_out, half_inner + outer_out
    xs = np.arange(-hi[0], hi[0] + step / 2, step)
    ys = np.arange(-hi[1], hi[1] + step / 2, step)
    X, Y = np.meshgrid(xs, ys)
    p = np.column_stack([X.ravel(), Y.ravel()])
    inside = (np.abs(p[:, 0]) < lo[0]) & (np.abs(p[:, 1]) < lo[1])
    return p[~inside]


class HeightMap:
    """The highest point of a cloud in each cell of the plane, over the region it covers."""

    def __init__(self, points_world: np.ndarray, lo_xy: np.ndarray, hi_xy: np.ndarray, cell: float = CELL):
        p = np.asarray(points_world, float)
        p = p[np.all(np.isfinite(p), axis=1)]
        self.lo, self.cell = np.asarray(lo_xy, float), float(cell)
        shape = np.ceil((np.asarray(hi_xy, float) - self.lo) / self.cell).astype(int) + 1
        self.z = np.full(shape, -np.inf)
        ij = np.floor((p[:, :2] - self.lo) / self.cell).astype(int)
        ok = np.all((ij >= 0) & (ij < shape), axis=1)
        np.maximum.at(self.z, (ij[ok, 0], ij[ok, 1]), p[ok, 2])

    def at(self, xy: np.ndarray) -> np.ndarray:
        """Heights at the points (-inf where the cloud shows nothing or off the map)."""
        ij = np.floor((xy - self.lo) / self.cell).astype(int)
        ok = np.all((ij >= 0) & (ij < self.z.shape), axis=-1)
        out = np.full(xy.shape[:-1], -np.inf)
        out[ok] = self.z[ij[ok, 0], ij[ok, 1]]
        return out


def point_spacing(points: np.ndarray, samples: int = 3000, seed: int = 0) -> float:
    """The median distance from a point to its nearest neighbour (on a random subset): a
    voxel-filtered cloud's voxel, a full-resolution one's pixel footprint."""
    from scipy.spatial import cKDTree

    p = np.asarray(points, float)
    if len(p) < 2:
        return 0.0
    pick = np.random.default_rng(seed).choice(len(p), min(samples, len(p)), replace=False)
    d, _ = cKDTree(p).query(p[pick], k=2)
    return float(np.median(d[:, 1]))


def measure_crate(
    points_world: np.ndarray,
    nominal: Crate,
    max_offset: float = 0.04,
    max_yaw_deg: float = 5.0,
    cell: float | None = None,
) -> CrateFit:
    """The crate's pose from a cloud (world frame) seen from above, searched within max_offset
    (m, each of x and y) and max_yaw_deg of workcell.yaml's pose (`nominal`). cell: the height
    map's (default the cloud's point spacing, at least CELL: every cell of a wall's top then
    holds a point). ValueError when no pose shows the crate (its walls hidden, or the cloud is
    of somewhere else)."""
    half = np.asarray(nominal.inner_size[:2], float) / 2.0
    top = nominal.floor_z + float(nominal.inner_size[2])
    reach = half + nominal.wall + OUTSIDE[1] + max_offset + 0.02
    p = np.asarray(points_world, float)
    p = p[np.all(np.isfinite(p), axis=1)]
    near = np.all(np.abs(p[:, :2] - nominal.center_xy) <= reach, axis=1)
    cell = max(CELL, point_spacing(p[near])) if cell is None else float(cell)
    step = max(SAMPLE, cell / 2.5)
    wall = _rect_band(half, step / 2, nominal.wall - step / 2, step)
    outside = _rect_band(half, nominal.wall + OUTSIDE[0], nominal.wall + OUTSIDE[1], 2 * step)
    hm = HeightMap(p[near], nominal.center_xy - reach, nominal.center_xy + reach, cell)

    def scores(poses: np.ndarray, every: int = 1) -> np.ndarray:
        """(score, wall share, outside share), each (n,), of poses (n, 3): x, y, yaw, on every
        `every`-th template sample."""
        c, s = np.cos(poses[:, 2]), np.sin(poses[:, 2])
        R = np.stack([np.stack([c, -s], -1), np.stack([s, c], -1)], -2)  # (n, 2, 2)

        def placed(local):
            return np.einsum("nij,mj->nmi", R, local) + poses[:, None, :2]

        zw = hm.at(placed(wall[::every]))
        zo = hm.at(placed(outside[::every]))
        wall_share = np.mean(np.abs(zw - top) < TOP_TOLERANCE, axis=1)
        outside_share = np.mean(zo > top - HIGH_BELOW_TOP, axis=1)
        return wall_share - outside_share, wall_share, outside_share

    def grid(centre, dxy, dyaw, n_xy, n_yaw):
        xs = centre[0] + np.linspace(-dxy, dxy, n_xy)
        ys = centre[1] + np.linspace(-dxy, dxy, n_xy)
        yaws = centre[2] + np.linspace(-dyaw, dyaw, n_yaw)
        X, Y, W = np.meshgrid(xs, ys, yaws, indexing="ij")
        return np.column_stack([X.ravel(), Y.ravel(), W.ravel()])

    best = np.array([*nominal.center_xy, 0.0])
    # coarse, then finer about the best: 4 mm and 1 deg, 1 mm and 0.25 deg, 0.25 mm and 0.05 deg
    # (the coarse search on a sixth of the samples: enough to place the best within a 4 mm step)
    for dxy, dyaw, n_xy, n_yaw, every in (
        (max_offset, np.radians(max_yaw_deg), int(2 * max_offset / 0.004) + 1, int(2 * max_yaw_deg) + 1, 6),
        (0.004, np.radians(1.0), 9, 9, 1),
        (0.001, np.radians(0.25), 9, 11, 1),
    ):
        poses = grid(best, dxy, dyaw, n_xy, n_yaw)
        chunks = np.array_split(poses, max(1, len(poses) // 256))
        total = np.concatenate([scores(chunk, every)[0] for chunk in chunks])
        best = poses[int(np.argmax(total))]
    score, wall_share, outside_share = (float(v[0]) for v in scores(best[None, :]))
    if score < MIN_SCORE:
        raise ValueError(
            f"no crate found: the best pose shows {wall_share:.0%} of the walls' tops and "
            f"{outside_share:.0%} of the band outside them high (a score of {score:.2f}, at least {MIN_SCORE} wanted)"
        )
    return CrateFit(best[:2].copy(), float(best[2]), score, wall_share, outside_share)
