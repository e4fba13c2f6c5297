"""Analytic grasp labels on the simulation's primitive fruit (ellipsoids, the banana's capsule
chain), for the grasp network's training data (Contact-GraspNet's representation).

Candidates are antipodal by construction: on an ellipsoid, closing lines through its centre
whose two contacts have normals within the friction cone of the closing direction; on a
capsule segment, closing lines across its axis. Closing directions are drawn near the
horizontal and approaches perpendicular to them within APPROACH_CONE of straight down: the
hand has to enter a crate, and grasps from the side of a fruit deep in it never fit. A
candidate is positive when the opening fits the gripper, the approach points down (SPEC's
under-table rule), the hand and fingers stay out of the workcell at the grasp and on the
approach from the pre-grasp, the hand body touches no fruit and nothing but the target lies
between the pads. Fingers may brush neighbours (soft fingers push them aside; the selection's
score weighs it): the label precision this gives is measured in MuJoCo trials.
The TCP is the contacts' midpoint (SPEC grasp convention: +z approach, +y closing)."""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from fruitpack.grasping.candidates import frame_from_axes, opening_for
from fruitpack.grasping.scoring import gripper_geometry, make_scorer, workcell_hits

FRICTION_CONE_DEG = 30.0
CLOSING_ELEVATION_DEG = 20.0  # closing directions within this of the horizontal
APPROACH_CONE_DEG = 35.0  # approaches within this of the most downward one
# Closing lines offset from the fruit's centre, in shares of its radius: (along the hand's x,
# towards the hand along the approach). Off-centre grasps keep the hand clear of crate walls
# and neighbours; the antipodal test decides which of them hold.
OFFSETS = np.array(
    [
        (0.0, 0.0),
        (0.0, 0.2),
        (0.0, 0.4),
        (0.2, 0.0),
        (-0.2, 0.0),
        (0.4, 0.0),
        (-0.4, 0.0),
        (0.2, 0.2),
        (-0.2, 0.2),
        (0.28, 0.28),
        (-0.28, 0.28),
    ]
)
SURFACE_SPACING = 0.004  # m between sampled surface points (collision checks)


@dataclass
class GraspLabels:
    """Candidates of one scene: TCP poses in world, widths (contact to contact), the fruit
    each belongs to, and whether it is a positive (collision-free, feasible) grasp."""

    poses: np.ndarray
    widths: np.ndarray
    fruit: np.ndarray
    positive: np.ndarray

    def contacts(self):
        """(N, 2, 3) the two contact points of each grasp, and (N, 2, 3) the baseline at each
        (unit, from that contact towards the other)."""
        y = self.poses[:, :3, 1]
        c = self.poses[:, :3, 3]
        h = (self.widths / 2)[:, None]
        return np.stack([c - h * y, c + h * y], axis=1), np.stack([y, -y], axis=1)


def fruit_geoms(world) -> list[tuple]:
    """(fruit index, geom id) of every fruit geom but stems."""
    out = []
    for g in range(world.model.ngeom):
        f = int(world._geom_to_fruit[g])
        if f >= 0 and not world.model.geom(g).name.endswith("/stem"):
            out.append((f, g))
    return out


def surface_points(world, spacing: float = SURFACE_SPACING) -> tuple:
    """Points on every fruit geom's surface (world) and the fruit each belongs to."""
    pts, owner = [], []
    rng = np.random.default_rng(0)
    for f, g in fruit_geoms(world):
        size = world.model.geom_size[g]
        R = world.data.geom_xmat[g].reshape(3, 3)
        c = world.data.geom_xpos[g]
        if world.model.geom_type[g] == mujoco.mjtGeom.mjGEOM_ELLIPSOID:
            area = 4 * np.pi * np.mean(size) ** 2
            d = rng.normal(size=(int(area / spacing**2) + 20, 3))
            local = d / np.linalg.norm(d, axis=1, keepdims=True) * size
        else:  # capsule: radius, half-length along local z
            r, h = size[0], size[1]
            n = int((2 * np.pi * r * 2 * h + 4 * np.pi * r * r) / spacing**2) + 20
            ang = rng.uniform(0, 2 * np.pi, n)
            z = rng.uniform(-h - r, h + r, n)
            cap = np.clip(np.abs(z) - h, 0, r)
            rad = np.sqrt(np.maximum(r * r - cap**2, 0))
            local = np.column_stack([rad * np.cos(ang), rad * np.sin(ang), z])
        pts.append(local @ R.T + c)
        owner.append(np.full(len(local), f))
    return np.concatenate(pts).astype(np.float32), np.concatenate(owner)


def _approaches(y: np.ndarray, n: int) -> np.ndarray:
    """n approach directions perpendicular to the closing direction y, spread over
    +-APPROACH_CONE_DEG about the most downward one."""
    down = np.array([0.0, 0.0, -1.0])
    a0 = down - np.dot(down, y) * y
    if np.linalg.norm(a0) < 1e-6:
        return np.zeros((0, 3))
    a0 /= np.linalg.norm(a0)
    side = np.cross(y, a0)
    ang = np.radians(np.linspace(-APPROACH_CONE_DEG, APPROACH_CONE_DEG, n))
    return np.cos(ang)[:, None] * a0 + np.sin(ang)[:, None] * side


def _closing_directions(rng: np.random.Generator, n: int) -> np.ndarray:
    """n unit closing directions (world) near the horizontal, at random azimuths."""
    az = rng.uniform(0.0, 2 * np.pi, n)  # y and -y put the camera housing on opposite sides
    el = np.radians(rng.uniform(-CLOSING_ELEVATION_DEG, CLOSING_ELEVATION_DEG, n))
    return np.column_stack([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)])


def _ellipsoid_chord(size, origin, d):
    """The chord of the ellipsoid (half-axes `size`, its own frame) along the unit direction
    d through `origin`: (t_min, t_max) or None where the line misses it."""
    q, e = origin / size, d / size
    A, B, C = e @ e, 2 * q @ e, q @ q - 1.0
    disc = B * B - 4 * A * C
    if disc <= 0:
        return None
    r = np.sqrt(disc)
    return (-B - r) / (2 * A), (-B + r) / (2 * A)


def _antipodal(n_lo, n_hi, d, cos_cone) -> bool:
    """Both outward contact normals lie within the friction cone about the closing line."""
    return n_lo @ -d >= cos_cone and n_hi @ d >= cos_cone


def candidate_grasps(world, rng: np.random.Generator, closings: int = 48, approaches: int = 7):
    """Antipodal candidates on every fruit: (poses (N, 4, 4) world, widths, fruit).

    Closing lines run through the fruit's centre and at OFFSETS from it (above it, towards
    the hand, and sideways along the hand's x): a shallower grasp keeps the hand higher over
    its neighbours and the fingertips off the crate floor, a sideways one keeps it off a
    wall; a chord is kept where both contacts are antipodal."""
    cos_cone = np.cos(np.radians(FRICTION_CONE_DEG))
    poses, widths, fruit = [], [], []
    for f, g in fruit_geoms(world):
        size = world.model.geom_size[g]
        R = world.data.geom_xmat[g].reshape(3, 3)
        c = world.data.geom_xpos[g]
        ellipsoid = world.model.geom_type[g] == mujoco.mjtGeom.mjGEOM_ELLIPSOID
        if ellipsoid:
            ys = _closing_directions(rng, closings)
            radius = float(np.mean(size))
        else:  # capsule: radius, half-length along local z; closing across its axis
            r, axis = size[0], R[:, 2]
            helper = np.array([0.0, 0.0, 1.0]) if abs(axis[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
            u = np.cross(axis, helper)
            u /= np.linalg.norm(u)
            v = np.cross(axis, u)
            ang = rng.uniform(0, 2 * np.pi, max(closings // 4, 4))
            ys = np.cos(ang)[:, None] * u + np.sin(ang)[:, None] * v
            radius = float(r)
        for y in ys:
            for z in _approaches(y, approaches):
                x = np.cross(y, z)
                # along a capsule's axis a sideways offset is only another point of the chain
                for lateral, shift in (OFFSETS if ellipsoid else OFFSETS[OFFSETS[:, 0] == 0]) * radius:
                    origin = c + lateral * x - shift * z
                    if ellipsoid:
                        dl, ol = R.T @ y, R.T @ (origin - c)
                        chord = _ellipsoid_chord(size, ol, dl)
                        if chord is None:
                            continue
                        lo, hi = (ol + chord[0] * dl), (ol + chord[1] * dl)
                        n_lo, n_hi = lo / size**2, hi / size**2
                        n_lo, n_hi = R @ (n_lo / np.linalg.norm(n_lo)), R @ (n_hi / np.linalg.norm(n_hi))
                        if not _antipodal(n_lo, n_hi, y, cos_cone):
                            continue
                        mid, width = origin + 0.5 * (chord[0] + chord[1]) * y, chord[1] - chord[0]
                    else:
                        # across a cylinder at `shift` from its axis, the contact normals tilt by
                        # asin(shift / r) out of the closing line
                        off = (origin - c) - ((origin - c) @ axis) * axis
                        h = off - (off @ y) * y
                        if np.linalg.norm(h) >= radius * np.sin(np.radians(FRICTION_CONE_DEG)):
                            continue
                        half = np.sqrt(radius**2 - h @ h)
                        mid, width = origin - (off @ y) * y, 2 * half
                    poses.append(frame_from_axes(z, y, mid)[0])
                    widths.append(width)
                    fruit.append(f)
    if not poses:
        return np.zeros((0, 4, 4)), np.zeros(0), np.zeros(0, int)
    return np.array(poses), np.array(widths), np.array(fruit)


def label_scene(
    world, rng: np.random.Generator, closings: int = 48, approaches: int = 7, approach_back: float | None = None
) -> GraspLabels:
    """approach_back: the pre-grasp's distance (m) the workcell check covers (default fruitpack.yaml's)."""
    if approach_back is None:
        from fruitpack.grasping.settings import GraspingSettings

        approach_back = GraspingSettings.from_config().selection.approach_back
    poses, widths, fruit = candidate_grasps(world, rng, closings, approaches)
    if not len(poses):
        return GraspLabels(poses, widths, fruit, np.zeros(0, bool))
    openings = opening_for(widths, gripper_geometry().max_opening)
    fits = widths + 0.004 <= gripper_geometry().max_opening
    down = poses[:, 2, 2] < 0.0
    points, owner = surface_points(world)
    scorer = make_scorer()
    positive = fits & down
    for f in np.unique(fruit):
        sel = np.nonzero((fruit == f) & positive)[0]
        if not len(sel):
            continue
        counts = scorer.score(poses[sel], openings[sel], points, (owner == f).astype(np.uint8))
        positive[sel] = (counts[:, 0] == 0) & (counts[:, 2] == 0)
    idx = np.nonzero(positive)[0]
    if len(idx):
        positive[idx] = ~workcell_hits(poses[idx], openings[idx], approach_back)
    return GraspLabels(poses, widths, fruit, positive)
