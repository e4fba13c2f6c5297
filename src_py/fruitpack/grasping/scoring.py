"""Collision scoring and grasp selection (thesis 3.3, eq. 3.2 and 3.3).

Counts come from the C++ `GripperCollisionScorer` (boxes from gripper.yaml, the one source).
Before scoring, a candidate reaching into the workcell may be moved back along its approach
(`back_off_from_workcell`, grasping.workcell_back_off). Selection: drop grasps from under the table (SPEC: roll and pitch from the straight-down grasp
within [-pi/2, pi/2], i.e. the approach must point down in world), drop grasps whose hand or
fingers would overlap the known workcell (crate walls, table, tray) at the grasp or on the
approach from the pre-grasp (the cloud sees the walls only from one side), drop any body
collision with the cloud and any finger with more than grasping.max_finger_points in it,
rescore score / (1 + a log(1 + finger) + b log(1 + collateral)) and sort. With
`modified_score=False` the generator's score is kept (the thesis's ablation)."""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache

import numpy as np

from fruitpack.grasping.candidates import GraspSet
from fruitpack.grasping.settings import SelectionSettings

# The straight-down grasp in world: approach along -z, closing along -y, x along +x.
R_STRAIGHT_DOWN = np.diag([1.0, -1.0, -1.0])


@cache
def gripper_geometry():
    from fruitpack import _core
    from fruitpack.robot import load_gripper_params

    p = load_gripper_params()
    g = _core.GripperGeometry()
    g.max_opening, g.finger_mount_z = p.max_opening, p.finger_mount_z
    g.finger_length, g.finger_width, g.finger_thickness = p.finger_length, p.finger_width, p.finger_thickness
    g.pad_thickness, g.pad_length = p.pad_thickness, p.pad_length
    for name, box in (("hand_box", p.hand_box), ("camera_housing", p.camera_housing)):
        b = _core.HandBox()
        b.center, b.size = box.center, box.size
        setattr(g, name, b)
    return g


def make_scorer():
    from fruitpack import _core

    return _core.GripperCollisionScorer(gripper_geometry())


class CloudCounts:
    """A detector's count function on this machine's C++ scorer: (grasps, points, target flags)
    -> (N, 3) body, finger, collateral counts. The cloud is indexed once and kept for as long
    as the same array comes back (a detection scores, deepens and rescores many candidate
    sets on one cloud; indexing 45k points takes longer than scoring 256 grasps). The array
    must not change in place while it is kept."""

    def __init__(self):
        self.scorer = make_scorer()
        self._points, self._cloud = None, None

    def __call__(self, grasps, points: np.ndarray, flags: np.ndarray) -> np.ndarray:
        from fruitpack import _core

        if points is not self._points:
            self._cloud = _core.ScoringCloud(np.asarray(points, np.float32), self.scorer.cell_size)
            self._points = points
        return self.scorer.score(grasps.poses, grasps.widths, self._cloud, np.asarray(flags, np.uint8))


def roll_pitch_from_straight_down(R_world_grasp: np.ndarray):
    """(roll, pitch) of each grasp's approach relative to the straight-down grasp (N, 3, 3)."""
    z = np.einsum("ij,njk->nik", R_STRAIGHT_DOWN.T, np.asarray(R_world_grasp).reshape(-1, 3, 3))[:, :, 2]
    pitch = np.arcsin(np.clip(z[:, 0], -1.0, 1.0))
    roll = np.arctan2(-z[:, 1], z[:, 2])
    return roll, pitch


def from_under_the_table(poses_cam: np.ndarray, T_world_cam: np.ndarray) -> np.ndarray:
    """True where a grasp's approach has a non-negative world +z component (SPEC, eq. 3.2)."""
    approach_world = np.einsum("ij,nj->ni", T_world_cam[:3, :3], poses_cam[:, :3, 2])
    return approach_world[:, 2] >= 0.0


def pad_rise(poses: np.ndarray, points: np.ndarray, pad_length: float, slab: float = 0.015) -> np.ndarray:
    """Per grasp (poses in the points' frame), m: how far its pads' lower edges end above the
    target's widest section (negative: below it), from the target points within `slab` of the
    pads' mid-plane (the section the fingers close on: a banana's across its body). The section
    is taken half the target's width below its top, along the grasp's own axes (a sphere's): the
    width is those points' extent along the closing axis (2nd to 98th percentile; not the grasp's
    opening, which a generator may widen for clearance), the top their highest point against the
    approach; no such points: -inf.
    Squeezed with its pads' lower edges on its upper half, a fruit on the crate floor pushes the
    fingers up by up to twice the grip force, and a Panda at its 20 N reflex stops (field runs:
    every dispose reflex came from grasps whose pads ended 22-28 mm over the fruit's centre)."""
    P = np.asarray(points, float).reshape(-1, 3)
    out = np.full(len(poses), -np.inf)
    if not len(P) or not len(poses):
        return out
    rel = P[None, :, :] - poses[:, None, :3, 3]  # (N, M, 3)
    near = np.abs(np.einsum("nmk,nk->nm", rel, poses[:, :3, 0])) < slab
    some = near.any(axis=1)
    if not some.any():
        return out
    up = np.where(near, -np.einsum("nmk,nk->nm", rel, poses[:, :3, 2]), -np.inf)  # over the TCP
    across = np.where(near, np.einsum("nmk,nk->nm", rel, poses[:, :3, 1]), np.nan)
    lo, hi = np.nanpercentile(across[some], [2.0, 98.0], axis=1)
    out[some] = -pad_length / 2.0 - (up[some].max(axis=1) - (hi - lo) / 2.0)
    return out


def modified_scores(scores: np.ndarray, finger: np.ndarray, collateral: np.ndarray, a: float, b: float) -> np.ndarray:
    return scores / (1.0 + a * np.log1p(finger) + b * np.log1p(collateral))


@dataclass
class Selection:
    grasps: GraspSet  # the kept candidates, best first, with the final score in .scores
    counts: np.ndarray  # (K, 3) body, finger, collateral of the kept ones
    original_scores: np.ndarray  # the generator's scores of the kept ones
    removed_under_table: int
    removed_body_collision: int  # the hand or camera housing in scene points, or a finger full of them
    removed_workcell: int = 0
    removed_high: int = 0  # pads ending too far above the target's widest section (pad_rise)

    @property
    def best(self) -> int | None:
        return 0 if len(self.grasps) else None


def select(
    grasps: GraspSet,
    points: np.ndarray,
    target: np.ndarray | None,
    T_world_cam: np.ndarray,
    settings: SelectionSettings,
    modified_score: bool = True,
    scorer=None,
    counts: np.ndarray | None = None,
    in_workcell: np.ndarray | None = None,
    boxes=None,
) -> Selection:
    """`counts` (N, 3): body, finger, collateral per grasp when already computed (the rt
    machine's scoring service); otherwise `scorer` (or the C++ scorer) computes them here.
    `in_workcell` (N,): which grasps reach into the workcell, when already known (as
    `back_off_from_workcell` returns it); otherwise computed here, against `boxes`
    (workcell_hits). settings.max_pad_rise (m;
    None or inf: off): grasps whose pads end further above the target's widest section are
    removed (pad_rise)."""
    a, b = settings.score_weight_a, settings.score_weight_b
    under_table_filter, remove_body = settings.under_table_filter, settings.remove_body_collisions
    keep = np.ones(len(grasps), bool)
    under = from_under_the_table(grasps.poses, T_world_cam) if under_table_filter else np.zeros(len(grasps), bool)
    keep &= ~under
    workcell_filter = settings.remove_workcell_collisions
    hits = np.zeros(len(grasps), bool)
    if workcell_filter and in_workcell is not None:
        hits = np.asarray(in_workcell, bool) & keep
    elif workcell_filter and keep.any():
        hits[keep] = workcell_hits(
            np.einsum("ij,njk->nik", T_world_cam, grasps.poses[keep]),
            grasps.widths[keep],
            settings.approach_back,
            boxes,
        )
    keep &= ~hits
    if counts is None:
        scorer = scorer or make_scorer()
        counts = scorer.score(
            grasps.poses,
            grasps.widths,
            np.asarray(points, np.float32),
            None if target is None else np.asarray(target, np.uint8),
        )
    counts = np.asarray(counts).reshape(len(grasps), 3)
    body = (counts[:, 0] > 0) & keep if remove_body else np.zeros(len(grasps), bool)
    # A finger full of scene points comes down on a fruit: the thesis only scores it (eq. 3.3),
    # but a fruit pressed into the pile cannot give, and the force trips the collision reflex.
    max_finger = settings.max_finger_points
    if remove_body and max_finger >= 0:
        body |= (counts[:, 1] > max_finger) & keep
    keep &= ~body
    max_rise = settings.max_pad_rise
    high = np.zeros(len(grasps), bool)
    if max_rise is not None and target is not None and keep.any():
        mask = np.asarray(target, bool)
        high[keep] = pad_rise(grasps.poses[keep], np.asarray(points)[mask], gripper_geometry().pad_length) > float(
            max_rise
        )
    keep &= ~high
    idx = np.nonzero(keep)[0]
    s = grasps.scores[idx]
    final = modified_scores(s, counts[idx, 1], counts[idx, 2], a, b) if modified_score else s.copy()
    order = idx[np.argsort(-final, kind="stable")]
    kept = grasps.subset(order)
    kept.scores = final[np.argsort(-final, kind="stable")]
    return Selection(
        kept, counts[order], grasps.scores[order], int(under.sum()), int(body.sum()), int(hits.sum()), int(high.sum())
    )


BACK_OFF_STEP = 0.005  # m


def back_off_from_workcell(
    grasps: GraspSet,
    T_world_cam: np.ndarray,
    max_back: float,
    approach_back: float,
    step: float = BACK_OFF_STEP,
    boxes=None,
) -> tuple[GraspSet, int, np.ndarray | None]:
    """Candidates whose gripper reaches into the workcell, moved back along their own approach in
    `step`s up to `max_back` to the first pose clear of it; the others as they are. A fruit lying
    low on the crate floor (a banana is 35 mm high) is grasped at its middle, and the fingertips
    hang half a pad below the TCP, into the floor; a few millimetres higher the pads still close
    on the fruit's widest part. A candidate still in the workcell at `max_back` is left for
    `select` to remove. Returns the grasps, how many were moved and which are still in the
    workcell (None where nothing was checked: `max_back` 0), for `select`'s `in_workcell`."""
    if max_back <= 0 or not len(grasps):
        return grasps, 0, None
    poses = grasps.poses.copy()
    world = np.einsum("ij,njk->nik", T_world_cam, poses)
    todo = workcell_hits(world, grasps.widths, approach_back, boxes)
    moved = 0
    for back in np.arange(1, int(round(max_back / step)) + 1) * step:
        idx = np.nonzero(todo)[0]
        if not len(idx):
            break
        shifted = world[idx].copy()
        shifted[:, :3, 3] -= back * shifted[:, :3, 2]
        clear = ~workcell_hits(shifted, grasps.widths[idx], approach_back, boxes)
        done = idx[clear]
        poses[done, :3, 3] -= back * poses[done, :3, 2]
        todo[done] = False
        moved += len(done)
    out = GraspSet(poses, grasps.widths, grasps.scores, dict(grasps.info))
    return out, moved, todo


def deepen(
    grasps: GraspSet,
    points: np.ndarray,
    flags: np.ndarray,
    T_world_cam: np.ndarray,
    max_depth: float,
    count_fn,
    max_finger_points: int,
    approach_back: float,
    step: float = BACK_OFF_STEP,
    boxes=None,
) -> tuple[GraspSet, np.ndarray]:
    """Candidates moved deeper along their own approach in `step`s up to `max_depth`, each to its
    deepest pose where the hand holds no scene point, no finger more than `max_finger_points`
    and the gripper stays clear of the workcell (it stops at the first step that fails; one that
    fails the first stays as it is). A grasp set on the contacts a camera sees from above closes
    its pads on a fruit above its widest section: squeezed there, the fruit pushes the fingers
    up, and the push, through the Panda's wrench estimate, trips its collision reflex (field
    runs: 15 of 58 reflexes came as the fingers closed). Returns the grasps and each one's
    added depth (m)."""
    depth = np.zeros(len(grasps))
    if max_depth <= 0 or not len(grasps):
        return grasps, depth
    poses = grasps.poses.copy()
    active = np.ones(len(grasps), bool)
    for d in np.arange(1, int(round(max_depth / step)) + 1) * step:
        idx = np.nonzero(active)[0]
        if not len(idx):
            break
        shifted = poses[idx].copy()
        shifted[:, :3, 3] += d * shifted[:, :3, 2]
        trial = GraspSet(shifted, grasps.widths[idx], grasps.scores[idx], {})
        counts = np.asarray(count_fn(trial, points, flags)).reshape(len(idx), 3)
        ok = (counts[:, 0] == 0) & (counts[:, 1] <= max_finger_points)
        if ok.any():
            world = np.einsum("ij,njk->nik", T_world_cam, shifted[ok])
            ok[np.nonzero(ok)[0][workcell_hits(world, trial.widths[ok], approach_back, boxes)]] = False
        depth[idx[ok]] = d
        active[idx[~ok]] = False
    out = poses.copy()
    out[:, :3, 3] += depth[:, None] * poses[:, :3, 2]
    return GraspSet(out, grasps.widths, grasps.scores, dict(grasps.info)), depth


def workcell_hits(poses_world: np.ndarray, widths: np.ndarray, approach_back: float, boxes=None) -> np.ndarray:
    """Per grasp (tcp poses in world): the gripper overlaps the workcell at the grasp or on the
    approach from the pre-grasp (`approach_back` m back along it, motion.z_offset). The crate walls count where the fixture
    may have left them (keep-out boxes): a hand clear only of the walls as described can meet
    the true ones and trip the Panda's collision reflex. boxes: static_boxes(keep_out=True) of
    the workcell in force (default workcell.yaml's)."""
    from fruitpack import _core
    from fruitpack.workcell import static_boxes

    boxes = static_boxes(keep_out=True) if boxes is None else boxes
    return np.array(
        _core.gripper_hits_workcell(gripper_geometry(), poses_world, list(widths), boxes, approach_back, 5), bool
    )
