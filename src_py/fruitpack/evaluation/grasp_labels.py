"""Analytic grasp labels on the simulation's true fruit shapes, for the grasp network's training
data (Contact-GraspNet's representation): the nominal primitives (ellipsoids, the banana's
capsule chain) and the field profile's convex meshes (irregular round fruit, the banana's
pieces), through one chord computation per shape.

Candidates are antipodal by construction: closing lines through a fruit whose two contacts have
outward normals within the friction cone of the closing direction. A round fruit is closed
through its centre and at OFFSETS from it; a banana piece across its axis. Closing directions
are drawn near the horizontal and approaches perpendicular to them within APPROACH_CONE of
straight down: the hand has to enter a crate, and grasps from the side of a fruit deep in it
never fit. Banana grasps are stem-aware: none on the end pieces (the tips, one of them under
the stem), where a grasp levers the fruit and crushes the thin end.

A candidate is positive when the opening fits the gripper, the approach points down (SPEC's
under-table rule), the hand and fingers stay out of the workcell at the grasp and on the
approach from the pre-grasp, the hand body touches no fruit, nothing but the target lies
between the pads, and (`reachable`) the arm reaches the grasp within its joint limits. Fingers
may brush neighbours (soft fingers push them aside; the selection's score weighs it): the label
precision this gives is measured in MuJoCo trials. The TCP is the contacts' midpoint (SPEC
grasp convention: +z approach, +y closing)."""

from __future__ import annotations

from dataclasses import dataclass, field

import mujoco
import numpy as np

from fruitpack.grasping.candidates import frame_from_axes, opening_for
from fruitpack.grasping.scoring import gripper_geometry, make_scorer, workcell_hits

FRICTION_CONE_DEG = 30.0
CLOSING_ELEVATION_DEG = 20.0  # closing directions within this of the horizontal
APPROACH_CONE_DEG = 35.0  # approaches within this of the most downward one
# Closing lines offset from a round fruit's centre, in shares of its radius: (along the hand's
# x, towards the hand along the approach). Off-centre grasps keep the hand clear of crate walls
# and neighbours; the antipodal test decides which of them hold. A banana piece takes only the
# offsets towards the hand (sideways along its axis is only another point of the chain), and
# PIECE_OFFSETS: its fingertips reach 2 cm below the pads' centre, and a banana lying on the
# floor is 3.5 cm thick, so only a grasp near the cone's limit (asin 0.5 = 30 deg) keeps them off
# the floor across its middle.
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
PIECE_OFFSETS = np.array([(0.0, 0.0), (0.0, 0.2), (0.0, 0.35), (0.0, 0.45), (0.0, 0.49)])
BANANA_TIP_PIECES = 1  # pieces at each end of a banana that take no grasp (stem-aware labels)
SURFACE_SPACING = 0.004  # m between sampled surface points (collision checks)


@dataclass
class GraspLabels:
    """Candidates of one scene: TCP poses in world, widths (contact to contact), the fruit
    each belongs to, and whether it is a positive (collision-free, feasible, and where checked
    reachable) grasp. `unreachable`: candidates positive but for the arm's reach (None: not
    checked)."""

    poses: np.ndarray
    widths: np.ndarray
    fruit: np.ndarray
    positive: np.ndarray
    unreachable: int | None = field(default=None)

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
    """Points on every fruit's true surface (world; primitives or meshes, the parts inside the
    fruit's own other geoms left out) and the fruit each belongs to."""
    from fruitpack.evaluation.surface import surface_samples

    pts, owner = [], []
    for f in range(len(world.fruit_body_ids)):
        s = surface_samples(world, f, spacing)
        pts.append(s)
        owner.append(np.full(len(s), f))
    return np.concatenate(pts).astype(np.float32), np.concatenate(owner)


# ----------------------------------------------------------------------------- shapes


@dataclass
class Part:
    """One geom of a fruit as the labeller sees it: a round body (closed through its centre)
    or a banana piece (closed across `axis`), with its chord function."""

    fruit: int
    round: bool
    centre: np.ndarray
    radius: float
    axis: np.ndarray | None
    chord: object  # (origins (L, 3), unit dirs (L, 3)) -> (t_lo, t_hi, n_lo, n_hi, hit)


def _ellipsoid_chords(size, R, c):
    def chord(origins, dirs):
        q, e = (origins - c) @ R / size, dirs @ R / size
        A, B, C = np.sum(e * e, 1), 2 * np.sum(q * e, 1), np.sum(q * q, 1) - 1.0
        disc = B * B - 4 * A * C
        hit = disc > 0
        r = np.sqrt(np.where(hit, disc, 0.0))
        t_lo, t_hi = (-B - r) / (2 * A), (-B + r) / (2 * A)
        normal = lambda t: _unit((q + t[:, None] * e) / size @ R.T)  # noqa: E731 (gradient of the quadric)
        return t_lo, t_hi, normal(t_lo), normal(t_hi), hit

    return chord


def _cylinder_chords(radius, axis, c):
    """A capsule piece as its cylinder (closing lines cross it away from the caps)."""

    def chord(origins, dirs):
        o = origins - c
        o_p = o - (o @ axis)[:, None] * axis
        d_p = dirs - (dirs @ axis)[:, None] * axis
        A, B, C = np.sum(d_p * d_p, 1), 2 * np.sum(o_p * d_p, 1), np.sum(o_p * o_p, 1) - radius**2
        disc = B * B - 4 * A * C
        hit = (disc > 0) & (A > 1e-12)
        r = np.sqrt(np.where(hit, disc, 0.0))
        A = np.where(hit, A, 1.0)
        t_lo, t_hi = (-B - r) / (2 * A), (-B + r) / (2 * A)
        normal = lambda t: _unit(o_p + t[:, None] * d_p)  # noqa: E731 (radial)
        return t_lo, t_hi, normal(t_lo), normal(t_hi), hit

    return chord


def _hull_chords(equations):
    """A convex mesh (MuJoCo collides its hull) as half-spaces n.x + b <= 0."""
    n, b = equations[:, :3], equations[:, 3]

    def chord(origins, dirs):
        nd, no = dirs @ n.T, origins @ n.T + b  # (L, F)
        with np.errstate(divide="ignore", invalid="ignore"):
            t = -no / nd
        entry = np.where(nd < -1e-12, t, -np.inf)
        exit_ = np.where(nd > 1e-12, t, np.inf)
        # a line parallel to a face and outside it misses the hull
        parallel_out = np.any((np.abs(nd) <= 1e-12) & (no > 0), axis=1)
        i_lo, i_hi = entry.argmax(1), exit_.argmin(1)
        rows = np.arange(len(origins))
        t_lo, t_hi = entry[rows, i_lo], exit_[rows, i_hi]
        hit = (t_lo < t_hi) & ~parallel_out & np.isfinite(t_lo) & np.isfinite(t_hi)
        return t_lo, t_hi, n[i_lo], n[i_hi], hit

    return chord


def _unit(v):
    return v / np.maximum(np.linalg.norm(v, axis=-1, keepdims=True), 1e-12)


def fruit_parts(world, stem_aware: bool = True) -> list[Part]:
    """Every graspable geom of the scene's fruit. Banana pieces (geoms fruitN/segI) at either
    end are left out when stem_aware."""
    from fruitpack.evaluation.surface import _hull

    m, d = world.model, world.data
    pieces_of = {}
    for f, g in fruit_geoms(world):
        name = m.geom(g).name
        if "/seg" in name:
            pieces_of.setdefault(f, []).append(int(name.rsplit("seg", 1)[1]))
    parts = []
    for f, g in fruit_geoms(world):
        name, gtype = m.geom(g).name, int(m.geom_type[g])
        R, c = d.geom_xmat[g].reshape(3, 3).copy(), d.geom_xpos[g].copy()
        piece = "/seg" in name
        if piece and stem_aware:
            i, n = int(name.rsplit("seg", 1)[1]), max(pieces_of[f]) + 1
            if i < BANANA_TIP_PIECES or i >= n - BANANA_TIP_PIECES:
                continue
        if gtype == mujoco.mjtGeom.mjGEOM_ELLIPSOID:
            size = m.geom_size[g].copy()
            parts.append(Part(f, True, c, float(np.mean(size)), None, _ellipsoid_chords(size, R, c)))
        elif gtype == mujoco.mjtGeom.mjGEOM_CAPSULE:
            r = float(m.geom_size[g][0])
            parts.append(Part(f, False, c, r, R[:, 2], _cylinder_chords(r, R[:, 2], c)))
        elif gtype == mujoco.mjtGeom.mjGEOM_MESH:
            hull = _hull(m, d, g)
            v = hull.points[hull.vertices]
            centre = v.mean(axis=0)
            if piece:  # the piece's axis: its vertices' main direction
                axis = np.linalg.svd(v - centre, full_matrices=False)[2][0]
                off = (v - centre) - np.outer((v - centre) @ axis, axis)
                radius = float(np.mean(np.linalg.norm(off, axis=1)))
                parts.append(Part(f, False, centre, radius, axis, _hull_chords(hull.equations)))
            else:
                radius = float(np.mean(np.linalg.norm(v - centre, axis=1)))
                parts.append(Part(f, True, centre, radius, None, _hull_chords(hull.equations)))
    return parts


# ----------------------------------------------------------------------------- candidates


def _approaches(y: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray]:
    """Per closing direction y (C, 3): n approach directions perpendicular to it, spread over
    +-APPROACH_CONE_DEG about the most downward one (C, n, 3), and which y have them (a
    vertical y has no downward approach)."""
    down = np.array([0.0, 0.0, -1.0])
    a0 = down - (y @ down)[:, None] * y
    ok = np.linalg.norm(a0, axis=1) > 1e-6
    a0 = _unit(a0)
    side = np.cross(y, a0)
    ang = np.radians(np.linspace(-APPROACH_CONE_DEG, APPROACH_CONE_DEG, n))
    return np.cos(ang)[None, :, None] * a0[:, None] + np.sin(ang)[None, :, None] * side[:, None], ok


def _closing_directions(rng: np.random.Generator, n: int) -> np.ndarray:
    """n unit closing directions (world) near the horizontal, at random azimuths."""
    az = rng.uniform(0.0, 2 * np.pi, n)  # y and -y put the camera housing on opposite sides
    el = np.radians(rng.uniform(-CLOSING_ELEVATION_DEG, CLOSING_ELEVATION_DEG, n))
    return np.column_stack([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)])


def _across(axis: np.ndarray, rng: np.random.Generator, n: int) -> np.ndarray:
    """n closing directions perpendicular to a piece's axis, within CLOSING_ELEVATION_DEG of
    the horizontal one (either way: y and -y put the camera housing on opposite sides)."""
    u = np.cross(axis, [0.0, 0.0, 1.0])  # horizontal, across the piece
    u = _unit(u if np.linalg.norm(u) > 1e-6 else np.cross(axis, [1.0, 0.0, 0.0]))
    v = np.cross(axis, u)
    ang = np.radians(rng.uniform(-CLOSING_ELEVATION_DEG, CLOSING_ELEVATION_DEG, n)) + np.pi * rng.integers(0, 2, n)
    return np.cos(ang)[:, None] * u + np.sin(ang)[:, None] * v


def candidate_grasps(world, rng: np.random.Generator, closings: int = 48, approaches: int = 7, stem_aware: bool = True):
    """Antipodal candidates on every fruit: (poses (N, 4, 4) world, widths, fruit)."""
    cos_cone = np.cos(np.radians(FRICTION_CONE_DEG))
    poses, widths, fruit = [], [], []
    for part in fruit_parts(world, stem_aware):
        # a banana piece is closed across its axis only: as many directions about it as a
        # round fruit gets over the sphere (a banana has few places to take)
        ys = _closing_directions(rng, closings) if part.round else _across(part.axis, rng, closings)
        zs, ok = _approaches(ys, approaches)
        ys, zs = ys[ok], zs[ok]
        if not len(ys):
            continue
        offsets = (OFFSETS if part.round else PIECE_OFFSETS) * part.radius
        # every (closing, approach, offset): lines through origin along y
        C, A, K = len(ys), approaches, len(offsets)
        y = np.broadcast_to(ys[:, None, None], (C, A, K, 3)).reshape(-1, 3)
        z = np.broadcast_to(zs[:, :, None], (C, A, K, 3)).reshape(-1, 3)
        x = np.cross(y, z)
        lateral = np.broadcast_to(offsets[None, None, :, 0], (C, A, K)).reshape(-1, 1)
        shift = np.broadcast_to(offsets[None, None, :, 1], (C, A, K)).reshape(-1, 1)
        origin = part.centre + lateral * x - shift * z
        t_lo, t_hi, n_lo, n_hi, hit = part.chord(origin, y)
        antipodal = hit & (np.sum(n_lo * -y, 1) >= cos_cone) & (np.sum(n_hi * y, 1) >= cos_cone)
        k = np.nonzero(antipodal)[0]
        if not len(k):
            continue
        mid = origin[k] + (0.5 * (t_lo[k] + t_hi[k]))[:, None] * y[k]
        poses.append(frame_from_axes(z[k], y[k], mid))
        widths.append(t_hi[k] - t_lo[k])
        fruit.append(np.full(len(k), part.fruit))
    if not poses:
        return np.zeros((0, 4, 4)), np.zeros(0), np.zeros(0, int)
    return np.concatenate(poses), np.concatenate(widths), np.concatenate(fruit)


# ----------------------------------------------------------------------------- reachability


class Reach:
    """Whether the arm reaches a TCP pose (world = panda_link0) within its joint limits: the
    C++ IK from the ready pose (over the table), its restarts included."""

    def __init__(self):
        from fruitpack import _core, paths
        from fruitpack.robot.params import load_robot_params

        self._core = _core
        self.kinematics = _core.RobotKinematics(paths.URDF_PATH.read_text(), "panda_link0", "panda_hand_tcp")
        self.seed = np.asarray(load_robot_params().ready_pose, float)

    def __call__(self, poses: np.ndarray) -> np.ndarray:
        out = np.zeros(len(poses), bool)
        for i, T in enumerate(poses):
            _, converged, _, _ = self._core.solve_ik(self.kinematics, T, self.seed)
            out[i] = converged
        return out


def label_scene(
    world,
    rng: np.random.Generator,
    closings: int = 48,
    approaches: int = 7,
    approach_back: float | None = None,
    stem_aware: bool = True,
    reach: Reach | None = None,
) -> GraspLabels:
    """approach_back: the pre-grasp's distance (m) the workcell check covers (default
    fruitpack.yaml's). reach: when given, positives the arm cannot reach become negatives
    (checked only on the otherwise positive ones: the IK is the cost)."""
    if approach_back is None:
        from fruitpack.grasping.settings import GraspingSettings

        approach_back = GraspingSettings.from_config().selection.approach_back
    poses, widths, fruit = candidate_grasps(world, rng, closings, approaches, stem_aware)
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
    unreachable = None
    if reach is not None:
        idx = np.nonzero(positive)[0]
        ok = reach(poses[idx])
        positive[idx[~ok]] = False
        unreachable = int(np.count_nonzero(~ok))
    return GraspLabels(poses, widths, fruit, positive, unreachable)
