"""The calibration board of workcell.yaml: an ArUco grid lying flat on the table. Its frame is
at the board's centre with x and y along the grid's columns and rows (the world's x and y in
the simulation) and z out of the printed face. Marker corners follow the detector's order
(TL, TR, BR, BL of the marker image, whose top edge faces the board's +y)."""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from fruitpack.vision.markers import detect_markers, make_detector, pose_from_corners
from fruitpack.workcell import load_workcell

BOARD_THICKNESS = 0.002  # m: the printed calibration board lying on the table

MIN_MARKERS = 4  # fewer visible markers give too coarse a board pose for calibration


@dataclass(frozen=True)
class CalibrationBoard:
    dictionary: str
    columns: int
    rows: int
    marker_size: float
    separation: float
    margin: float
    first_id: int
    center_xy: np.ndarray

    @staticmethod
    def from_config(cfg: dict | None = None) -> CalibrationBoard:
        b = cfg or load_workcell()["calibration_board"]
        cols, rows = (int(v) for v in b["markers"])
        if cols < 1 or rows < 1 or float(b["marker_size"]) <= 0 or float(b["separation"]) < 0:
            raise ValueError("calibration_board: markers, marker_size and separation must be positive")
        return CalibrationBoard(
            b["dictionary"],
            cols,
            rows,
            float(b["marker_size"]),
            float(b["separation"]),
            float(b["margin"]),
            int(b["first_id"]),
            np.array(b["center"], dtype=float),
        )

    @property
    def grid_size(self) -> np.ndarray:
        """x, y extent of the markers (without the margin)."""
        pitch = self.marker_size + self.separation
        return np.array([self.columns * pitch - self.separation, self.rows * pitch - self.separation])

    @property
    def size(self) -> np.ndarray:
        """x, y extent of the printed board, margin included."""
        return self.grid_size + 2 * self.margin

    @property
    def ids(self):
        return range(self.first_id, self.first_id + self.columns * self.rows)

    def world_pose(self, height: float = 0.0) -> np.ndarray:
        """The board frame in world where the simulation puts it (face `height` above the table)."""
        T = np.eye(4)
        T[:2, 3] = self.center_xy
        T[2, 3] = height
        return T

    def marker_corners(self, marker_id: int) -> np.ndarray:
        """(4, 3) corners of one marker in the board frame, in detection order."""
        k = marker_id - self.first_id
        if not 0 <= k < self.columns * self.rows:
            raise KeyError(f"marker {marker_id} is not on the board")
        row, col = divmod(k, self.columns)
        pitch = self.marker_size + self.separation
        w, h = self.grid_size
        cx = -w / 2 + col * pitch + self.marker_size / 2
        cy = h / 2 - row * pitch - self.marker_size / 2
        s = self.marker_size / 2
        return np.array([[cx - s, cy + s, 0.0], [cx + s, cy + s, 0.0], [cx + s, cy - s, 0.0], [cx - s, cy - s, 0.0]])

    def image(self, pixels_per_marker: int = 240) -> np.ndarray:
        """The printable board (grey, uint8): its top row is the board's +y edge."""
        ppm = pixels_per_marker / self.marker_size
        width, height = (int(round(v * ppm)) for v in self.size)
        img = np.full((height, width), 255, np.uint8)
        dic = cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, self.dictionary))
        pitch = (self.marker_size + self.separation) * ppm
        for k, mid in enumerate(self.ids):
            row, col = divmod(k, self.columns)
            x0 = int(round(self.margin * ppm + col * pitch))
            y0 = int(round(self.margin * ppm + row * pitch))
            img[y0 : y0 + pixels_per_marker, x0 : x0 + pixels_per_marker] = cv2.aruco.generateImageMarker(
                dic, mid, pixels_per_marker
            )
        return img


@dataclass
class BoardObservation:
    T_cam_board: np.ndarray  # 4x4 pose of the board in the camera's optical frame
    ids: list
    reprojection_px: float  # RMS over all corners used


def observe_board(
    image: np.ndarray,
    K: np.ndarray,
    dist: np.ndarray | None = None,
    board: CalibrationBoard | None = None,
    detector=None,
) -> BoardObservation | None:
    """The board's pose from every board marker found (one PnP over all their corners), or
    None with fewer than MIN_MARKERS visible."""
    board = board or CalibrationBoard.from_config()
    found: dict[int, np.ndarray] = detect_markers(image, detector or make_detector(board.dictionary))
    ids = sorted(i for i in found if i in board.ids)
    if len(ids) < MIN_MARKERS:
        return None
    obj = np.concatenate([board.marker_corners(i) for i in ids])
    img = np.concatenate([found[i] for i in ids])
    solved = pose_from_corners(obj, img, K, dist, cv2.SOLVEPNP_IPPE)
    return None if solved is None else BoardObservation(solved[0], ids, solved[1])
