"""A fruit's defects, its grade and its best side.

A defect is a round patch on the skin: its kind (bruise, rot, scar), the direction from the
fruit's centre to the patch's centre in the fruit's body frame, and its diameter on the skin.
Its angular radius seen from the centre is diameter / (2 r) for a fruit of mean radius r (a
patch of a few cm on a 7 cm fruit: the small-patch approximation is within a few degrees)."""

from __future__ import annotations

from dataclasses import asdict, dataclass
from functools import cache

import numpy as np
import yaml

from fruitpack import paths
from fruitpack.robot.transforms import sphere_directions

GRADING_PATH = paths.DESCRIPTION_CONFIG / "grading.yaml"
DEFECT_KINDS = ("bruise", "rot", "scar")


@dataclass(frozen=True)
class Defect:
    kind: str  # DEFECT_KINDS
    direction: tuple[float, float, float]  # unit vector, fruit body frame
    diameter: float  # m, on the skin

    def __post_init__(self):
        if self.kind not in DEFECT_KINDS:
            raise ValueError(f"unknown defect kind '{self.kind}'; known: {', '.join(DEFECT_KINDS)}")
        if not np.isfinite(self.diameter) or self.diameter <= 0:
            raise ValueError(f"a defect's diameter must be positive and finite, got {self.diameter}")
        n = float(np.linalg.norm(self.direction))
        if not np.isfinite(n) or abs(n - 1.0) > 1e-6:
            raise ValueError(f"a defect's direction must be a unit vector, got {self.direction}")

    def to_dict(self) -> dict:
        return asdict(self)

    @staticmethod
    def from_dict(d: dict) -> Defect:
        return Defect(str(d["kind"]), tuple(float(v) for v in d["direction"]), float(d["diameter"]))


SIDE_CANDIDATES = sphere_directions(2000)  # 4.5 deg apart: finer than any defect here


def side_clearance(defects, radius: float, directions) -> np.ndarray:
    """Angle (rad) from each direction (body frame, (N, 3) or (3,)) to the nearest defect's
    edge, negative inside a defect; +inf on a fruit without defects."""
    u = np.atleast_2d(np.asarray(directions, float))
    if not defects:
        return np.full(len(u), np.inf)
    d = np.array([x.direction for x in defects])
    half = np.array([x.diameter / (2.0 * radius) for x in defects])
    angles = np.arccos(np.clip(u @ d.T, -1.0, 1.0))
    return (angles - half).min(axis=1)


def best_side(defects, radius: float) -> tuple[np.ndarray, float]:
    """(direction, clearance rad): the side of the skin farthest from every defect's edge
    (any side, here +z, on a fruit without defects)."""
    if not defects:
        return np.array([0.0, 0.0, 1.0]), float("inf")
    c = side_clearance(defects, radius, SIDE_CANDIDATES)
    i = int(np.argmax(c))
    return SIDE_CANDIDATES[i].copy(), float(c[i])


@dataclass(frozen=True)
class GradingStandard:
    """One fruit kind's grades (grading.yaml): grades best first, the last the reject."""

    fruit: str
    grades: tuple[str, ...]
    limits: dict  # kind -> {grade: largest summed diameter m}; a kind absent from a grade: none allowed
    visible_half_angle: float  # rad
    tolerance: float  # rad

    @property
    def reject(self) -> str:
        return self.grades[-1]

    def summed_diameter(self, defects, kind: str) -> float:
        """The diameter of a circle of the kind's summed area (the standards' "aggregating")."""
        return float(np.sqrt(sum(x.diameter**2 for x in defects if x.kind == kind)))

    def grade(self, defects) -> str:
        """The best grade whose every limit the defects meet, else the reject."""
        for g in self.grades[:-1]:
            if all(self._meets(defects, kind, g) for kind in DEFECT_KINDS):
                return g
        return self.reject

    def _meets(self, defects, kind: str, grade: str) -> bool:
        total = self.summed_diameter(defects, kind)
        if total == 0.0:
            return True
        limit = self.limits.get(kind, {}).get(grade)
        return limit is not None and total <= limit

    def is_reject(self, defects) -> bool:
        return self.grade(defects) == self.reject

    def best_side_up(self, defects, radius: float, up_in_body) -> bool:
        """Whether the fruit lies best side up: the clearance round the direction that points up
        (world z in the fruit's body frame) is within tolerance of the best the fruit allows,
        capped at the visible hemisphere (grading.yaml best_side)."""
        if not defects:
            return True
        up = np.asarray(up_in_body, float)
        up = up / np.linalg.norm(up)
        _, best = best_side(defects, radius)
        here = float(side_clearance(defects, radius, up)[0])
        return here >= min(best, self.visible_half_angle) - self.tolerance


@cache
def _load() -> dict:
    with open(paths.require(GRADING_PATH)) as f:
        return yaml.safe_load(f)


def graded_kinds() -> tuple[str, ...]:
    """The fruit kinds grading.yaml has a standard for."""
    return tuple(_load())


def load_standard(fruit: str) -> GradingStandard:
    cfg = _load()
    if fruit not in cfg:
        raise ValueError(f"no grading standard for '{fruit}' in {GRADING_PATH.name}; graded kinds: {', '.join(cfg)}")
    c = cfg[fruit]
    grades = tuple(c["grades"])
    if len(grades) < 2:
        raise ValueError(f"{fruit}: a standard needs at least one grade and the reject")
    unknown = set(c["limits"]) - set(DEFECT_KINDS)
    if unknown:
        raise ValueError(f"{fruit}: limits for unknown defect kinds {sorted(unknown)}")
    for kind, per_grade in c["limits"].items():
        if set(per_grade) - set(grades[:-1]):
            raise ValueError(f"{fruit}: {kind} limits name grades not in {grades[:-1]}")
        order = [per_grade[g] for g in grades[:-1] if g in per_grade]
        if order != sorted(order):
            raise ValueError(f"{fruit}: {kind} limits must not shrink from a grade to a lower one")
        named = [g in per_grade for g in grades[:-1]]
        if any(a and not b for a, b in zip(named, named[1:])):
            raise ValueError(f"{fruit}: {kind} allowed in a grade must be allowed in every lower one")
    b = c["best_side"]
    return GradingStandard(
        fruit,
        grades,
        {k: dict(v) for k, v in c["limits"].items()},
        float(np.radians(b["visible_half_angle_deg"])),
        float(np.radians(b["tolerance_deg"])),
    )
