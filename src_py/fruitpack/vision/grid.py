"""The tray grid (thesis 3.2.2): the two ArUco markers give the tray pose (refined by the
plate's depth where aligned depth is given); every cell pose follows from the tray geometry
of workcell.yaml; a cell is occupied when the image at its projected centre differs in
colour from the tray's plate."""

from __future__ import annotations

from dataclasses import dataclass, field

import cv2
import numpy as np

from fruitpack.vision.markers import TrayPoseEstimate, detect_markers, make_detector, solve_tray_pose
from fruitpack.workcell import Tray, tray

OCCUPIED_LAB_DISTANCE = 25.0  # mean Lab distance from the plate colour that marks a fruit
DISC_RADIUS_M = 0.015  # the patch tested around each cell centre


@dataclass
class GridResult:
    found: bool
    status: str  # why not, when not found
    T_cam_tray: np.ndarray | None = None
    cells: list[tuple[int, int]] = field(default_factory=list)  # (row, col) of the fruit cells
    cell_poses_cam: list[np.ndarray] = field(default_factory=list)  # 4x4, camera frame, row-major
    occupied: list[bool] = field(default_factory=list)
    reprojection_px: float = 0.0

    def disposability_image(self, t: Tray) -> np.ndarray:
        """mono8, one pixel per cell (rows x cols): 255 free, 0 occupied or a marker cell."""
        img = np.zeros((t.rows, t.cols), np.uint8)
        for (r, c), occ in zip(self.cells, self.occupied):
            img[r, c] = 0 if occ else 255
        return img


def _project(points_cam: np.ndarray, K: np.ndarray) -> np.ndarray:
    uv = (K @ points_cam.T).T
    return uv[:, :2] / uv[:, 2:3]


class GridDetector:
    def __init__(self, t: Tray | None = None):
        self.tray = t or tray()
        self.detector = make_detector()

    def cell_poses(self, T_cam_tray: np.ndarray) -> list[np.ndarray]:
        """Poses of the fruit cells' centres (on the plate) in the camera frame; axes = the tray's."""
        out = []
        for r, c in self.tray.fruit_cells():
            T = np.eye(4)
            T[:3, 3] = self.tray.cell_center_local(r, c)
            out.append(T_cam_tray @ T)
        return out

    def refine_with_depth(self, T_cam_tray: np.ndarray, depth: np.ndarray, K: np.ndarray) -> np.ndarray:
        """Tilt and height of the tray from the depth of its plate (a plane fit near the cells'
        corners), yaw and in-plane position from the markers. Two 4 cm markers seen straight
        on leave the tilt poorly determined (planar PnP's ambiguity); the plate's depth fixes it."""
        t = self.tray
        q = t.pitch / 2 - t.rim_width - 0.006
        local = np.array(
            [
                t.cell_center_local(r, c) + [sx * q, sy * q, 0.0]
                for r, c in t.fruit_cells()
                for sx in (-1, 1)
                for sy in (-1, 1)
            ]
        )
        pc = (T_cam_tray[:3, :3] @ local.T).T + T_cam_tray[:3, 3]
        uv = np.round(_project(pc, K)).astype(int)
        h, w = depth.shape
        ok = (uv[:, 0] >= 0) & (uv[:, 0] < w) & (uv[:, 1] >= 0) & (uv[:, 1] < h)
        z = np.zeros(len(uv))
        z[ok] = depth[uv[ok, 1], uv[ok, 0]]
        # Keep plate pixels: valid depth close to the marker-based prediction (not fruit, not holes).
        ok &= np.isfinite(z) & (z > 0) & (np.abs(z - pc[:, 2]) < 0.02)
        if ok.sum() < 12:
            return T_cam_tray
        pts = np.column_stack([(uv[ok, 0] - K[0, 2]) / K[0, 0] * z[ok], (uv[ok, 1] - K[1, 2]) / K[1, 1] * z[ok], z[ok]])
        centroid = pts.mean(axis=0)
        normal = np.linalg.svd(pts - centroid)[2][2]
        if normal @ T_cam_tray[:3, 2] < 0:
            normal = -normal
        R = T_cam_tray[:3, :3]
        x = R[:, 0] - (R[:, 0] @ normal) * normal
        x /= np.linalg.norm(x)
        out = T_cam_tray.copy()
        out[:3, :3] = np.column_stack([x, np.cross(normal, x), normal])
        # The plate's plane passes through the centroid; move the origin onto it along the ray.
        o = T_cam_tray[:3, 3]
        out[:3, 3] = o * ((centroid @ normal) / (o @ normal))
        return out

    def detect(
        self, rgb: np.ndarray, K: np.ndarray, dist: np.ndarray | None = None, depth: np.ndarray | None = None
    ) -> GridResult:
        if rgb is None or rgb.ndim != 3 or rgb.shape[2] != 3 or rgb.size == 0:
            return GridResult(False, "the image must be a non-empty colour image")
        corners = detect_markers(rgb, self.detector)
        wanted = [mid for _, _, mid in self.tray.marker_cells]
        missing = [m for m in wanted if m not in corners]
        if missing:
            return GridResult(False, f"marker(s) {missing} not visible")
        est: TrayPoseEstimate | None = solve_tray_pose(corners, K, dist, self.tray)
        if est is None:
            return GridResult(False, "tray pose did not solve")
        T = est.T_cam_tray if depth is None else self.refine_with_depth(est.T_cam_tray, depth, K)
        cells = self.tray.fruit_cells()
        poses = self.cell_poses(T)
        occupied = self._occupancy(rgb, K, T, cells)
        return GridResult(True, "", T, cells, poses, occupied, est.reprojection_px)

    def _occupancy(self, rgb: np.ndarray, K: np.ndarray, T_cam_tray: np.ndarray, cells) -> list[bool]:
        t = self.tray
        lab = cv2.cvtColor(rgb, cv2.COLOR_RGB2LAB).astype(np.float32)
        h, w = rgb.shape[:2]

        def samples(points_local: np.ndarray) -> np.ndarray:
            pc = (T_cam_tray[:3, :3] @ points_local.T).T + T_cam_tray[:3, 3]
            uv = np.round(_project(pc, K)).astype(int)
            ok = (uv[:, 0] >= 0) & (uv[:, 0] < w) & (uv[:, 1] >= 0) & (uv[:, 1] < h) & (pc[:, 2] > 0)
            return lab[uv[ok, 1], uv[ok, 0]]

        # The plate's colour: near each cell's corners, where a round fruit leaves the plate visible.
        q = t.pitch / 2 - t.rim_width - 0.006
        corners = np.array([[sx * q, sy * q, 0.0] for sx in (-1, 1) for sy in (-1, 1)])
        plate = np.concatenate([samples(t.cell_center_local(r, c) + corners) for r, c in cells])
        if len(plate) == 0:
            return [False] * len(cells)
        plate_colour = np.median(plate, axis=0)
        disc = np.array(
            [
                [DISC_RADIUS_M * np.cos(a) * f, DISC_RADIUS_M * np.sin(a) * f, 0.0]
                for f in (0.0, 0.5, 1.0)
                for a in np.linspace(0, 2 * np.pi, 12, endpoint=False)
            ]
        )
        out = []
        for r, c in cells:
            patch = samples(t.cell_center_local(r, c) + disc)
            dist = np.linalg.norm(patch - plate_colour, axis=1) if len(patch) else np.zeros(1)
            out.append(bool(np.mean(dist) > OCCUPIED_LAB_DISTANCE))
        return out

    def debug_image(self, rgb: np.ndarray, K: np.ndarray, result: GridResult) -> np.ndarray:
        """The image with each cell centre drawn: green free, red occupied (for rviz)."""
        img = cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR).copy()
        if not result.found:
            cv2.putText(img, result.status, (10, 30), cv2.FONT_HERSHEY_SIMPLEX, 0.7, (0, 0, 255), 2)
            return img
        centres = np.array([T[:3, 3] for T in result.cell_poses_cam])
        for (u, v), occ in zip(_project(centres, K), result.occupied):
            cv2.circle(img, (int(round(u)), int(round(v))), 8, (0, 0, 255) if occ else (0, 200, 0), 2)
        return img
