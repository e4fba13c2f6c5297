"""Workcell geometry (table, crate, tray, camera) and the fruit catalogue.

Read from fruitpack_description/config/workcell.yaml and fruit.yaml: the one source shared by
the simulation, the planner's collision checks and the grid detector.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache

import numpy as np
import yaml

from fruitpack import paths

FRUIT_KINDS = ("apple", "orange", "lemon", "peach", "banana")


@cache
def load_workcell() -> dict:
    with open(paths.require(paths.DESCRIPTION_CONFIG / "workcell.yaml")) as f:
        return yaml.safe_load(f)


@cache
def load_fruit_catalogue() -> dict[str, dict]:
    with open(paths.require(paths.DESCRIPTION_CONFIG / "fruit.yaml")) as f:
        return yaml.safe_load(f)


@dataclass(frozen=True)
class Crate:
    center_xy: np.ndarray
    inner_size: np.ndarray
    wall: float
    floor: float

    @property
    def floor_z(self) -> float:
        return 0.0 + self.floor  # the crate stands on the table top (z = 0)

    def inner_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        lo = np.array([*(self.center_xy - self.inner_size[:2] / 2), self.floor_z])
        hi = np.array([*(self.center_xy + self.inner_size[:2] / 2), self.floor_z + self.inner_size[2]])
        return lo, hi


def crate(cfg: dict | None = None) -> Crate:
    """cfg: a workcell.yaml mapping (a node's from the parameter server); default the file's."""
    c = (cfg or load_workcell())["crate"]
    return Crate(
        np.array(c["center"], float),
        np.array(c["inner_size"], float),
        float(c["wall_thickness"]),
        float(c["floor_thickness"]),
    )


@dataclass(frozen=True)
class Tray:
    center_xy: np.ndarray
    yaw: float
    rows: int
    cols: int
    pitch: float
    plate: float
    rim_height: float
    rim_width: float
    marker_size: float
    marker_margin: float
    marker_cells: list[tuple[int, int, int]]

    @property
    def top_z(self) -> float:
        """Height of the plate's top face, where fruit rests."""
        return self.plate

    @property
    def size_xy(self) -> np.ndarray:
        return np.array([self.cols * self.pitch, self.rows * self.pitch])

    def rotation(self) -> np.ndarray:
        c, s = np.cos(self.yaw), np.sin(self.yaw)
        return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])

    def cell_center_local(self, row: int, col: int) -> np.ndarray:
        """Centre of a cell on the plate's top face, in the tray frame (origin at the plate's
        top-face centre)."""
        x = (col - (self.cols - 1) / 2.0) * self.pitch
        y = (row - (self.rows - 1) / 2.0) * self.pitch
        return np.array([x, y, 0.0])

    def pose(self) -> np.ndarray:
        """4x4 pose of the tray frame in world."""
        T = np.eye(4)
        T[:3, :3] = self.rotation()
        T[:3, 3] = [self.center_xy[0], self.center_xy[1], self.top_z]
        return T

    def cell_center_world(self, row: int, col: int) -> np.ndarray:
        T = self.pose()
        return T[:3, :3] @ self.cell_center_local(row, col) + T[:3, 3]

    def marker_cell_set(self):
        return {(r, c) for r, c, _ in self.marker_cells}

    def fruit_cells(self) -> list[tuple[int, int]]:
        """The cells that take fruit, row-major."""
        taken = self.marker_cell_set()
        return [(r, c) for r in range(self.rows) for c in range(self.cols) if (r, c) not in taken]


def tray(cfg: dict | None = None) -> Tray:
    """cfg: a workcell.yaml mapping (a node's from the parameter server); default the file's."""
    t = (cfg or load_workcell())["tray"]
    m = t["markers"]
    return Tray(
        center_xy=np.array(t["center"], float),
        yaw=float(t["yaw"]),
        rows=int(t["rows"]),
        cols=int(t["cols"]),
        pitch=float(t["cell_pitch"]),
        plate=float(t["plate_thickness"]),
        rim_height=float(t["rim_height"]),
        rim_width=float(t["rim_width"]),
        marker_size=float(m["size"]),
        marker_margin=float(m["white_margin"]),
        marker_cells=[tuple(int(v) for v in cell) for cell in m["cells"]],
    )


def _look_pose(poses: dict, name: str, what: str) -> np.ndarray:
    """4x4 pose in world of a camera's optical frame at `eye`, looking at `target`, optical x
    along world -y, from a workcell.yaml mapping of named {eye, target}."""
    from fruitpack.robot.transforms import look_at_matrix

    if name not in poses:
        raise ValueError(f"unknown {what} '{name}'; known: {', '.join(poses)}")
    T = np.eye(4)
    T[:3, :3] = look_at_matrix(poses[name]["eye"], poses[name]["target"])
    T[:3, 3] = poses[name]["eye"]
    return T


def view_pose(name: str, cfg: dict | None = None) -> np.ndarray:
    """The camera's optical frame at a named view of workcell.yaml (`top`, `tray`; cfg: a
    workcell mapping, default the file's)."""
    return _look_pose((cfg or load_workcell())["views"], name, "view")


# The hand at the inspection station: approach straight down, fingers closing along world y (the
# cameras on world x see the sides the fingers leave free).
R_STATION = np.array([[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, -1.0]])


def inspection_camera_pose(name: str, cfg: dict | None = None) -> np.ndarray:
    """An inspection camera's optical frame (workcell.yaml inspection)."""
    return _look_pose((cfg or load_workcell())["inspection"]["cameras"], name, "inspection camera")


def reject_bin_bounds(cfg: dict | None = None) -> tuple[np.ndarray, np.ndarray] | None:
    """(lo, hi) corners in world of the reject bin's inside (workcell.yaml reject_bin; its floor's
    top to its walls' top), None where the workcell has none."""
    r = (cfg or load_workcell()).get("reject_bin")
    if r is None:
        return None
    c, size, floor = np.asarray(r["center"], float), np.asarray(r["inner_size"], float), float(r["floor_thickness"])
    lo = np.array([c[0] - size[0] / 2, c[1] - size[1] / 2, floor])
    return lo, lo + size


def in_reject_bin(position, bounds, above: float = 0.05) -> bool:
    """A point (a fruit's centre) over the reject bin's floor, inside its walls, at most `above`
    over its rim (bounds: reject_bin_bounds; None: no bin)."""
    if bounds is None:
        return False
    p, (lo, hi) = np.asarray(position, float), bounds
    return bool(np.all(p[:2] >= lo[:2]) and np.all(p[:2] <= hi[:2]) and p[2] < hi[2] + above)


def static_boxes(keep_out: bool = False, cfg: dict | None = None) -> list[tuple[str, np.ndarray, np.ndarray]]:
    """The workcell's rigid furniture as (name, 4x4 pose of the box centre, half sizes), from
    the C++ core's one derivation (fruitpack::workcellBoxes), which the planner node uses too.
    keep_out: the crate walls grown by where the fixture may leave them (fruitpack::keepOutBoxes,
    what the grasp filter keeps the gripper out of). cfg: a workcell.yaml mapping (a node's from
    the parameter server); default the file's."""
    from fruitpack import _core

    g = workcell_geometry(cfg)
    boxes = _core.keep_out_boxes(g) if keep_out else _core.workcell_boxes(g)
    return [(name, np.array(pose), np.array(half)) for name, pose, half in boxes]


def workcell_geometry(cfg: dict | None = None):
    """workcell.yaml (or the mapping `cfg`) as the C++ core's WorkcellGeometry."""
    from fruitpack import _core

    wc = cfg or load_workcell()
    g = _core.WorkcellGeometry()
    g.table_center, g.table_size = wc["table"]["center"], wc["table"]["size"]
    c = wc["crate"]
    g.crate_center, g.crate_inner_size = c["center"], c["inner_size"]
    g.crate_wall, g.crate_floor = c["wall_thickness"], c["floor_thickness"]
    g.crate_yaw = np.radians(float(c.get("yaw_deg", 0.0)))  # absent: in its fixture; set once measured
    g.crate_position_tolerance = c["placement_tolerance"]["position"]
    g.crate_yaw_tolerance = np.radians(c["placement_tolerance"]["yaw_deg"])
    t = wc["tray"]
    g.tray_center, g.tray_yaw = t["center"], t["yaw"]
    g.tray_rows, g.tray_cols, g.tray_pitch = t["rows"], t["cols"], t["cell_pitch"]
    g.tray_plate, g.tray_rim_height = t["plate_thickness"], t["rim_height"]
    r = wc.get("reject_bin")  # absent: a cell without one (no grading)
    if r is not None:
        g.reject_center, g.reject_inner_size = r["center"], r["inner_size"]
        g.reject_wall, g.reject_floor = r["wall_thickness"], r["floor_thickness"]
    return g
