"""The true surface of a simulated fruit and how much of it a cloud covers, for eval-nbv."""

from __future__ import annotations

import mujoco
import numpy as np
from scipy.spatial import ConvexHull, cKDTree

from fruitpack.robot.transforms import sphere_directions

COVERAGE_RADIUS = 0.006  # m
SURFACE_SPACING = 0.004  # m
SPHERE, ELLIPSOID, CAPSULE, MESH = (
    int(t)
    for t in (
        mujoco.mjtGeom.mjGEOM_SPHERE,
        mujoco.mjtGeom.mjGEOM_ELLIPSOID,
        mujoco.mjtGeom.mjGEOM_CAPSULE,
        mujoco.mjtGeom.mjGEOM_MESH,
    )
)


def surface_samples(world, fruit: int, spacing: float = SURFACE_SPACING) -> np.ndarray:
    """Points on the fruit's true surface in world, about `spacing` apart: its ellipsoid,
    capsule or convex mesh geoms (the field profile's irregular shapes; the stem and the skin
    defects' patches left out),
    without the parts inside another of its geoms."""
    m, d = world.model, world.data
    body = world.fruit_body_ids[fruit]
    geoms = [
        g
        for g in range(m.ngeom)
        if m.geom_bodyid[g] == body and not m.geom(g).name.endswith("/stem") and "_defect" not in m.geom(g).name
    ]  # a skin defect's patch (sim.defects) is paint on the skin, not more of it
    hulls = {g: _hull(m, d, g) for g in geoms if int(m.geom_type[g]) == MESH}
    pieces = []
    for g in geoms:
        if g in hulls:
            pts = _hull_surface(hulls[g], spacing)
        else:
            local = _geom_surface(int(m.geom_type[g]), m.geom_size[g], spacing)
            pts = local @ d.geom_xmat[g].reshape(3, 3).T + d.geom_xpos[g]
        for h in geoms:
            if h == g:
                continue
            if h in hulls:
                inside = np.all(pts @ hulls[h].equations[:, :3].T + hulls[h].equations[:, 3] < -1e-4, axis=1)
            else:
                inside = _inside(int(m.geom_type[h]), m.geom_size[h], d.geom_xmat[h].reshape(3, 3), d.geom_xpos[h], pts)
            pts = pts[~inside]
        pieces.append(pts)
    return np.vstack(pieces)


def _hull(m, d, g):
    """The convex hull in world of a mesh geom (MuJoCo collides and renders its hull)."""
    mesh = int(m.geom_dataid[g])
    adr, n = int(m.mesh_vertadr[mesh]), int(m.mesh_vertnum[mesh])
    return ConvexHull(m.mesh_vert[adr : adr + n] @ d.geom_xmat[g].reshape(3, 3).T + d.geom_xpos[g])


def _hull_surface(hull, spacing: float, seed: int = 0) -> np.ndarray:
    """Points on a hull's faces, uniform by area, one per spacing^2 (a fixed generator: the same
    samples for the same fruit)."""
    tri = hull.points[hull.simplices]  # (F, 3, 3)
    area = 0.5 * np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1)
    n = max(int(area.sum() / spacing**2), 50)
    rng = np.random.default_rng(seed)
    face = rng.choice(len(tri), size=n, p=area / area.sum())
    a, b = rng.random((2, n))
    flip = a + b > 1
    a[flip], b[flip] = 1 - a[flip], 1 - b[flip]
    t = tri[face]
    return t[:, 0] + a[:, None] * (t[:, 1] - t[:, 0]) + b[:, None] * (t[:, 2] - t[:, 0])


def _geom_surface(gtype: int, size: np.ndarray, spacing: float) -> np.ndarray:
    if gtype in (SPHERE, ELLIPSOID):
        axes = np.full(3, size[0]) if gtype == SPHERE else size[:3]
        area = 4 * np.pi * (np.prod(axes) ** (2 / 3))  # close enough for fruit-like ellipsoids
        return sphere_directions(max(int(area / spacing**2), 50)) * axes
    if gtype == CAPSULE:
        r, half = size[0], size[1]
        n_ring = max(int(2 * np.pi * r / spacing), 8)
        zs = np.arange(-half, half + 1e-9, spacing)
        a = 2 * np.pi * np.arange(n_ring) / n_ring
        side = np.column_stack(
            [
                np.repeat(r * np.cos(a)[None], len(zs), 0).ravel(),
                np.repeat(r * np.sin(a)[None], len(zs), 0).ravel(),
                np.repeat(zs, n_ring),
            ]
        )
        cap = sphere_directions(max(int(4 * np.pi * r**2 / spacing**2), 20)) * r
        caps = np.vstack([cap[cap[:, 2] > 0] + [0, 0, half], cap[cap[:, 2] < 0] - [0, 0, half]])
        return np.vstack([side, caps])
    raise ValueError(f"no surface sampler for geom type {gtype}")


def _inside(gtype, size, R, p, pts, shrink=1e-4) -> np.ndarray:
    local = (pts - p) @ R
    if gtype in (SPHERE, ELLIPSOID):
        axes = np.full(3, size[0]) if gtype == SPHERE else size[:3]
        return np.sum((local / (axes - shrink)) ** 2, axis=1) < 1.0
    if gtype == CAPSULE:
        z = np.clip(local[:, 2], -size[1], size[1])
        return np.linalg.norm(local - np.column_stack([0 * z, 0 * z, z]), axis=1) < size[0] - shrink
    return np.zeros(len(pts), bool)


def coverage(surface: np.ndarray, observed: np.ndarray, radius: float = COVERAGE_RADIUS) -> float:
    """Share of the surface samples with an observed point within `radius`."""
    if len(observed) == 0 or len(surface) == 0:
        return 0.0
    dist, _ = cKDTree(observed).query(surface, distance_upper_bound=radius)
    return float(np.mean(np.isfinite(dist)))
