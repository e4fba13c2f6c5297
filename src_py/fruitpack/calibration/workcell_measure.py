"""Measuring where the crate and the tray really stand, and writing it into workcell.yaml.

- The tray from its cells: the grid detector's free cells in world (from the markers, seen
  after a motion to the tray view) matched to the tray's fruit cells, then a rigid 2-D fit.
- The crate from its inner corners touched with the TCP (or measured otherwise), in the order
  CRATE_CORNERS names them, also a rigid 2-D fit of the known inner rectangle.

Each fit gives the pose and the residual at every point: a residual over MAX_RESIDUAL_MM means
a wrong corner, a corner out of order or a cell matched to its neighbour, and nothing is
written. workcell.yaml is edited line by line, so that its comments stay.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from fruitpack.workcell import Tray, tray

MAX_RESIDUAL_MM = 5.0  # a touched corner or a detected cell further than this from the fit: refused
# The crate's inner corners in the order they are touched, as signs of (x, y) in the crate's frame.
CRATE_CORNERS = ((-1, -1), (1, -1), (1, 1), (-1, 1))


@dataclass
class PlanarFit:
    center_xy: np.ndarray
    yaw: float
    residuals_mm: np.ndarray

    def as_dict(self) -> dict:
        return {
            "center": [round(float(v), 4) for v in self.center_xy],
            "yaw_deg": round(float(np.degrees(self.yaw)), 3),
            "points": len(self.residuals_mm),
            "max_residual_mm": round(float(np.max(self.residuals_mm)), 2),
        }


def fit_rigid_2d(model_xy, measured_xy) -> PlanarFit:
    """The rotation about z and the translation that carry model points onto measured ones
    (least squares, Kabsch in 2-D), with each point's residual. The model's origin goes to
    center_xy."""
    a, b = np.asarray(model_xy, float), np.asarray(measured_xy, float)
    if a.shape != b.shape or a.ndim != 2 or a.shape[1] != 2:
        raise ValueError("the model and measured points are two equal lists of x, y")
    if len(a) < 2 or not np.all(np.isfinite(b)):
        raise ValueError("at least two finite points are needed for a pose")
    ca, cb = a.mean(axis=0), b.mean(axis=0)
    h = (a - ca).T @ (b - cb)
    yaw = float(np.arctan2(h[0, 1] - h[1, 0], h[0, 0] + h[1, 1]))
    R = np.array([[np.cos(yaw), -np.sin(yaw)], [np.sin(yaw), np.cos(yaw)]])
    t = cb - R @ ca
    residuals = np.linalg.norm(a @ R.T + t - b, axis=1) * 1e3
    return PlanarFit(t, yaw, residuals)


def _checked(fit: PlanarFit, what: str) -> PlanarFit:
    worst = float(np.max(fit.residuals_mm))
    if worst > MAX_RESIDUAL_MM:
        k = int(np.argmax(fit.residuals_mm))
        raise ValueError(
            f"{what}: point {k + 1} lies {worst:.1f} mm from the fit (at most {MAX_RESIDUAL_MM:g}): "
            "a wrong or out-of-order point; nothing written"
        )
    return fit


def crate_from_corners(corners_xy, cfg: dict) -> PlanarFit:
    """The crate's centre and yaw from 3 or 4 of its inner corners, in CRATE_CORNERS' order."""
    pts = np.asarray(corners_xy, float)
    if pts.ndim != 2 or pts.shape[1] != 2 or not 3 <= len(pts) <= 4:
        raise ValueError("the crate needs 3 or 4 inner corners, each x, y")
    half = np.asarray(cfg["crate"]["inner_size"][:2], float) / 2.0
    model = np.array(CRATE_CORNERS[: len(pts)], float) * half
    return _checked(fit_rigid_2d(model, pts), "crate")


def tray_from_cells(cells_world, cfg: dict) -> PlanarFit:
    """The tray's centre and yaw from detected cell centres (world, x y z or 4x4 poses), each
    matched to the nearest fruit cell of the nominal tray."""
    t: Tray = tray(cfg)
    pts = np.array([np.asarray(c, float)[:3, 3] if np.ndim(c) == 2 else np.asarray(c, float)[:3] for c in cells_world])
    if len(pts) < 3:
        raise ValueError(f"{len(pts)} tray cells seen: at least 3 are needed")
    cells = t.fruit_cells()
    nominal = np.array([t.cell_center_world(r, c)[:2] for r, c in cells])
    local = np.array([t.cell_center_local(r, c)[:2] for r, c in cells])
    match = [int(np.argmin(np.linalg.norm(nominal - p[:2], axis=1))) for p in pts]
    if len(set(match)) < len(match):
        raise ValueError("two detected cells match one tray cell: the tray is off by half a cell or more")
    return _checked(fit_rigid_2d(local[match], pts[:, :2]), "tray")


# `  center: [0.45, -0.26]   # comment` inside a top-level section
_LIST_KEY = r"^(?P<lead>\s+{key}:\s*)\[[^\]]*\](?P<rest>.*)$"
_SCALAR_KEY = r"^(?P<lead>\s+{key}:\s*)[-+0-9.eE]+(?P<rest>.*)$"


def _section_span(lines: list[str], section: str) -> tuple[int, int]:
    start = next((k for k, line in enumerate(lines) if line.rstrip() == f"{section}:"), None)
    if start is None:
        raise ValueError(f"workcell.yaml has no top-level '{section}:' section")
    end = next((k for k in range(start + 1, len(lines)) if lines[k] and not lines[k][0].isspace()), len(lines))
    return start + 1, end


def _replace_key(lines: list[str], section: str, key: str, value: str, pattern: str) -> None:
    lo, hi = _section_span(lines, section)
    rx = re.compile(pattern.format(key=re.escape(key)))
    for k in range(lo, hi):
        m = rx.match(lines[k])
        if m and len(m.group("lead")) - len(m.group("lead").lstrip()) == 2:  # the section's own key
            lines[k] = f"{m.group('lead')}{value}{m.group('rest')}"
            return
    raise ValueError(f"workcell.yaml's '{section}:' has no '{key}:' line to replace")


def write_poses(path: Path, crate: PlanarFit | None = None, tray_fit: PlanarFit | None = None) -> None:
    """crate.center, and tray.center and tray.yaw, replaced in place (comments kept). The crate
    has no yaw in workcell.yaml (a fixtured crate): the caller checks it against the tolerance."""
    lines = Path(path).read_text().split("\n")
    if crate is not None:
        x, y = crate.center_xy
        _replace_key(lines, "crate", "center", f"[{x:.4f}, {y:.4f}]", _LIST_KEY)
    if tray_fit is not None:
        x, y = tray_fit.center_xy
        _replace_key(lines, "tray", "center", f"[{x:.4f}, {y:.4f}]", _LIST_KEY)
        _replace_key(lines, "tray", "yaw", f"{tray_fit.yaw:.5f}", _SCALAR_KEY)
    Path(path).write_text("\n".join(lines))
