"""What the views of one fruit saw of its skin, in the hand's frame (ROS-free).

The skin is a sphere of the fruit's radius about its centre (the grasp's centre: the fruit moves
with the hand) cut into `cells` equal cells. A view votes on every cell it sees: the cell's
centre projected into the view's per-pixel classes (background, skin, one per defect kind),
where the skin there faces the camera and the pixel is not background (the classes must call a
finger or a neighbour background: the detector does, told which fruit by its crop's disc
channel). A cell takes the class most
views gave it; defects are the connected cells of a kind, each with the diameter of a disc of
their area (the standards measure defects so: grading.yaml)."""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cache

import numpy as np

from fruitpack.grading.standard import DEFECT_KINDS, Defect
from fruitpack.robot.transforms import sphere_directions

# Per-pixel classes of the defect detector's output (and of the sim's labels).
BACKGROUND, SKIN = 0, 1
CLASSES = ("background", "skin", *DEFECT_KINDS)
FACING_MIN = 0.2  # cos of the steepest skin a view is trusted on (78 deg from facing the camera)


@dataclass
class SkinMap:
    radius: float  # m
    cells: int = 1500
    directions: np.ndarray = field(init=False)  # (cells, 3) hand frame
    votes: np.ndarray = field(init=False)  # (cells, len(CLASSES)) views' votes

    def __post_init__(self):
        if not np.isfinite(self.radius) or self.radius <= 0:
            raise ValueError(f"a skin map needs a positive radius, got {self.radius}")
        self.directions = sphere_directions(self.cells)
        self.votes = np.zeros((self.cells, len(CLASSES)))

    @property
    def cell_area(self) -> float:
        return 4.0 * np.pi * self.radius**2 / self.cells

    def add_view(self, classes: np.ndarray, K: np.ndarray, T_world_cam: np.ndarray, centre, R_world_hand) -> int:
        """Vote with one view: classes (H, W) ints of CLASSES, the camera's intrinsics K and pose,
        the fruit's centre (world) and the hand's rotation (world) when the view was taken. The
        number of cells it saw."""
        c = np.asarray(centre, float)
        R = np.asarray(R_world_hand, float)
        normals = self.directions @ R.T  # world
        points = c + self.radius * normals
        eye = T_world_cam[:3, 3]
        to_eye = eye - points
        facing = np.einsum("ij,ij->i", normals, to_eye) / np.linalg.norm(to_eye, axis=1)
        p_cam = (points - eye) @ T_world_cam[:3, :3]  # rows: R^T (p - eye)
        front = (facing > FACING_MIN) & (p_cam[:, 2] > 1e-3)
        uv = (p_cam[front] @ np.asarray(K, float).T)[:, :2] / p_cam[front, 2:3]
        col, row = np.round(uv[:, 0]).astype(int), np.round(uv[:, 1]).astype(int)
        h, w = classes.shape
        inside = (row >= 0) & (row < h) & (col >= 0) & (col < w)
        idx = np.flatnonzero(front)[inside]
        got = classes[row[inside], col[inside]]
        own = got != BACKGROUND  # a finger, a neighbour or the background: this view did not see the skin
        np.add.at(self.votes, (idx[own], got[own]), 1.0)
        return int(own.sum())

    def seen(self) -> np.ndarray:
        return self.votes.sum(axis=1) > 0

    def coverage(self) -> float:
        return float(self.seen().mean())

    def labels(self) -> np.ndarray:
        """Each cell's class (BACKGROUND where no view saw it). A tie between skin and a defect
        goes to the defect (one clear look at a blemish outweighs a glancing one that missed
        it), and between defects to the graver: rot, then bruise, then scar."""
        order = [CLASSES.index(k) for k in ("rot", "bruise", "scar")] + [SKIN]
        best = np.array(order)[np.argmax(self.votes[:, order], axis=1)]
        return np.where(self.seen(), best, BACKGROUND)

    def defects(self, min_cells: int = 1, neighbours: int = 6) -> list[Defect]:
        """The seen defects: connected cells of one kind (each cell joined to its `neighbours`
        nearest), at least `min_cells` of them, each a Defect at their mean direction with the
        diameter of their area."""
        from scipy.sparse import coo_matrix
        from scipy.sparse.csgraph import connected_components

        labels = self.labels()
        rows, cols = _neighbour_pairs(self.cells, neighbours)
        out = []
        for k, kind in enumerate(DEFECT_KINDS):
            cells = np.flatnonzero(labels == 2 + k)
            if len(cells) == 0:
                continue
            member = np.zeros(self.cells, bool)
            member[cells] = True
            keep = member[rows] & member[cols]
            graph = coo_matrix((np.ones(keep.sum()), (rows[keep], cols[keep])), shape=(self.cells, self.cells))
            _, comp = connected_components(graph, directed=False)
            for c in np.unique(comp[cells]):
                group = cells[comp[cells] == c]
                if len(group) < min_cells:
                    continue
                d = self.directions[group].sum(axis=0)
                d /= np.linalg.norm(d)
                diameter = 2.0 * np.sqrt(len(group) * self.cell_area / np.pi)
                out.append(Defect(kind, tuple(float(v) for v in d), float(diameter)))
        return out


@cache
def _neighbour_pairs(cells: int, neighbours: int) -> tuple[np.ndarray, np.ndarray]:
    """(cell, neighbour) index pairs of the lattice of `cells` directions, each cell with its
    `neighbours` nearest (and itself): the same for every skin map of that many cells."""
    from scipy.spatial import cKDTree

    directions = sphere_directions(cells)
    _, nn = cKDTree(directions).query(directions, k=neighbours + 1)
    return np.repeat(np.arange(cells), neighbours + 1), nn.ravel()
