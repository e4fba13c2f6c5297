"""A set of grasp candidates as arrays: poses of panda_hand_tcp in the cloud's frame (+z the
approach, +y the closing direction), the finger opening and the generator's score."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass
class GraspSet:
    poses: np.ndarray  # (N, 4, 4)
    widths: np.ndarray  # (N,) m, the opening the fingers close from
    scores: np.ndarray  # (N,) the generator's confidence, higher is better
    info: dict = field(default_factory=dict)

    def __post_init__(self):
        self.poses = np.asarray(self.poses, float).reshape(-1, 4, 4)
        self.widths = np.asarray(self.widths, float).reshape(-1)
        self.scores = np.asarray(self.scores, float).reshape(-1)
        if not (len(self.poses) == len(self.widths) == len(self.scores)):
            raise ValueError("poses, widths and scores must have one entry per grasp")

    def __len__(self) -> int:
        return len(self.poses)

    def subset(self, index) -> GraspSet:
        return GraspSet(self.poses[index], self.widths[index], self.scores[index], dict(self.info))

    @staticmethod
    def empty() -> GraspSet:
        return GraspSet(np.zeros((0, 4, 4)), np.zeros(0), np.zeros(0))

    @staticmethod
    def concatenate(sets) -> GraspSet:
        sets = [s for s in sets if len(s)]
        if not sets:
            return GraspSet.empty()
        return GraspSet(
            np.concatenate([s.poses for s in sets]),
            np.concatenate([s.widths for s in sets]),
            np.concatenate([s.scores for s in sets]),
        )


def frame_from_axes(approach: np.ndarray, closing: np.ndarray, position: np.ndarray) -> np.ndarray:
    """4x4 poses from approach (z) and closing (y) directions, y made orthogonal to z;
    x = y cross z. Arrays (N, 3) or single vectors."""
    z = np.atleast_2d(approach).astype(float)
    z = z / np.linalg.norm(z, axis=1, keepdims=True)
    y = np.atleast_2d(closing).astype(float)
    y = y - np.sum(y * z, axis=1, keepdims=True) * z
    y = y / np.linalg.norm(y, axis=1, keepdims=True)
    x = np.cross(y, z)
    T = np.tile(np.eye(4), (len(z), 1, 1))
    T[:, :3, 0], T[:, :3, 1], T[:, :3, 2] = x, y, z
    T[:, :3, 3] = np.atleast_2d(position)
    return T


CLEARANCE = 0.01  # m each side: the fingers open this much wider than the fruit


def opening_for(widths, max_opening: float):
    """The finger opening a grasp of contact-to-contact `widths` closes from: CLEARANCE wider
    each side, at most the gripper's `max_opening`."""
    return np.minimum(np.asarray(widths) + 2 * CLEARANCE, max_opening)
