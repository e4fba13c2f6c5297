"""The geometric baseline: antipodal grasps on the target's segmented cloud, GPD-like
(candidate hands around sampled surface points, kept where both pads would meet surface
whose normal lies along the closing direction).

For each sampled point of the target: approach directions (against the surface normal, along
the camera ray, straight down in world) and hand rotations about the approach; the target's
points in the column the fingers sweep give the visible width across the closing axis and
the top along the approach; the pads' centre goes half that width below the top (plus
`depths` offsets), and the candidate counts the points near each side's extreme whose normals
lie within `friction_deg` of the closing axis. Score = the weaker side's count over `full_support` (clipped to 1), times the
square of the hand's span over the widest span found on the target: the widest slice of a
fruit is its equator through its centre, where a parallel gripper holds it best."""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from fruitpack.grasping.candidates import GraspSet, frame_from_axes
from fruitpack.grasping.generators import GraspGenerator


def estimate_normals(points: np.ndarray, k: int = 12, viewpoint=None) -> np.ndarray:
    """PCA normals from k neighbours, turned towards the viewpoint (the camera; default the origin)."""
    viewpoint = np.zeros(3) if viewpoint is None else np.asarray(viewpoint, float)
    tree = cKDTree(points)
    _, idx = tree.query(points, k=min(k, len(points)))
    nb = points[idx] - points[idx].mean(axis=1, keepdims=True)
    cov = np.einsum("nki,nkj->nij", nb, nb)
    _, vecs = np.linalg.eigh(cov)
    normals = vecs[:, :, 0]
    flip = np.sum(normals * (viewpoint - points), axis=1) < 0
    normals[flip] *= -1
    return normals


class AntipodalGraspSampler(GraspGenerator):
    name = "geometric"

    def __init__(
        self,
        samples: int = 48,
        rotations: int = 8,
        depths=(-0.01, 0.0, 0.01),
        friction_deg: float = 35.0,
        full_support: int = 6,
        side_band: float = 0.006,
        clearance: float = 0.01,
        min_clearance: float = 0.002,
        seed: int = 0,
    ):
        from fruitpack.grasping.scoring import gripper_geometry

        g = gripper_geometry()
        self.max_opening, self.pad_length, self.finger_width = g.max_opening, g.pad_length, g.finger_width
        self.samples, self.rotations, self.depths = samples, rotations, np.asarray(depths, float)
        self.cos_friction = np.cos(np.radians(friction_deg))
        self.full_support, self.side_band, self.clearance = full_support, side_band, clearance
        self.min_clearance = min_clearance
        self.seed = seed

    def generate(self, points, target, T_world_cam, image=None) -> GraspSet:
        points = np.asarray(points, float)
        target = np.asarray(target, bool)
        tp = points[target]
        tp = tp[np.all(np.isfinite(tp), axis=1)]
        if len(tp) < 20:
            out = GraspSet.empty()
            out.info["reason"] = f"the target has {len(tp)} points (at least 20 needed)"
            return out
        normals = estimate_normals(tp)
        rng = np.random.default_rng(self.seed)
        seeds = rng.choice(len(tp), size=min(self.samples, len(tp)), replace=False)
        down_cam = T_world_cam[:3, :3].T @ np.array([0.0, 0.0, -1.0])
        sets = []
        for i in seeds:
            p, n = tp[i], normals[i]
            for approach in (-n, p / np.linalg.norm(p), down_cam):
                sets.append(self._hands(p, approach, tp, normals))
        grasps = GraspSet.concatenate(sets)
        if len(grasps):
            spans = np.concatenate([s.info["spans"] for s in sets if len(s)])
            grasps.scores = grasps.scores * (spans / spans.max()) ** 2
        grasps.info["candidates_tried"] = len(seeds) * 3 * self.rotations * len(self.depths)
        return grasps

    def _hands(self, p: np.ndarray, approach: np.ndarray, tp: np.ndarray, normals: np.ndarray) -> GraspSet:
        z = approach / np.linalg.norm(approach)
        helper = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
        u = np.cross(z, helper)
        u /= np.linalg.norm(u)
        v = np.cross(z, u)
        angles = np.arange(self.rotations) * np.pi / self.rotations  # closing is symmetric beyond pi
        closings = np.cos(angles)[:, None] * u + np.sin(angles)[:, None] * v
        near = np.linalg.norm(tp - p, axis=1) < self.max_opening + 0.03
        q_all, n_all = tp[near] - p, normals[near]
        poses, widths, scores, spans = [], [], [], []
        for y in closings:
            x = np.cross(y, z)
            lx, ly, lz = q_all @ x, q_all @ y, q_all @ z
            # The column the fingers sweep along the approach, through the seed point.
            column = (np.abs(lx) <= self.finger_width / 2) & (np.abs(ly) <= self.max_opening / 2)
            if column.sum() < 8:
                continue
            y_in, z_in, n_in = ly[column], lz[column], n_all[column] @ y
            lo, hi = y_in.min(), y_in.max()
            span = hi - lo
            if span + 2 * self.min_clearance > self.max_opening or lo >= 0 or hi <= 0:
                continue
            left = np.sum((y_in > hi - self.side_band) & (n_in > self.cos_friction))
            right = np.sum((y_in < lo + self.side_band) & (n_in < -self.cos_friction))
            support = min(left, right)
            if support == 0:
                continue
            # The pads' centre half the visible width below the target's top along the approach:
            # through the middle of a round fruit, or of a banana lying across the fingers.
            top = z_in.min()
            for offset in self.depths:
                centre = p + z * (top + span / 2 + offset) + y * (lo + hi) / 2
                poses.append(frame_from_axes(z, y, centre)[0])
                widths.append(min(span + 2 * self.clearance, self.max_opening))
                scores.append(min(1.0, support / self.full_support))
                spans.append(span)
        if not poses:
            return GraspSet.empty()
        return GraspSet(np.array(poses), np.array(widths), np.array(scores), {"spans": np.array(spans)})
