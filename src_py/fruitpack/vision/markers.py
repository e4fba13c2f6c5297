"""ArUco markers of the tray: detection (AprilTag corner refinement) and the tray pose solved
from the corners of both markers together (one 4 cm marker alone gives mm-level depth error)."""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from fruitpack.workcell import Tray, load_workcell, tray


def make_detector(dictionary: str | None = None) -> cv2.aruco.ArucoDetector:
    aruco = cv2.aruco
    name = dictionary or load_workcell()["tray"]["markers"]["dictionary"]
    params = aruco.DetectorParameters()
    params.cornerRefinementMethod = aruco.CORNER_REFINE_APRILTAG
    return aruco.ArucoDetector(aruco.getPredefinedDictionary(getattr(aruco, name)), params)


def detect_markers(image: np.ndarray, detector: cv2.aruco.ArucoDetector | None = None) -> dict[int, np.ndarray]:
    """id -> (4, 2) image corners (TL, TR, BR, BL in the marker's own orientation)."""
    if image.ndim == 3:
        image = cv2.cvtColor(image, cv2.COLOR_RGB2GRAY)
    corners, ids, _ = (detector or make_detector()).detectMarkers(image)
    if ids is None:
        return {}
    return {int(i): c.reshape(4, 2).astype(np.float64) for c, i in zip(corners, ids.ravel())}


def marker_corners_in_tray(t: Tray, marker_id: int) -> np.ndarray:
    """(4, 3) corners of a marker in the tray frame, in detection order. The marker's x and y
    run along the tray's x and y; its face lies on top of its board, at rim height."""
    for row, col, mid in t.marker_cells:
        if mid == marker_id:
            c = t.cell_center_local(row, col) + np.array([0.0, 0.0, t.rim_height + 0.0005])
            h = t.marker_size / 2
            return c + np.array([[-h, h, 0.0], [h, h, 0.0], [h, -h, 0.0], [-h, -h, 0.0]])
    raise KeyError(f"marker {marker_id} is not on the tray")


@dataclass
class TrayPoseEstimate:
    T_cam_tray: np.ndarray  # 4x4 pose of the tray frame in the camera (optical) frame
    ids: list
    reprojection_px: float


def solve_tray_pose(
    corners: dict[int, np.ndarray], K: np.ndarray, dist: np.ndarray | None = None, t: Tray | None = None
) -> TrayPoseEstimate | None:
    """Tray pose from every tray marker found (all corners in one PnP). None unless all of the
    tray's markers are visible."""
    t = t or tray()
    wanted = [mid for _, _, mid in t.marker_cells]
    if not all(mid in corners for mid in wanted):
        return None
    obj = np.concatenate([marker_corners_in_tray(t, mid) for mid in wanted])
    img = np.concatenate([corners[mid] for mid in wanted])
    solved = pose_from_corners(obj, img, K, dist, cv2.SOLVEPNP_SQPNP)
    return None if solved is None else TrayPoseEstimate(solved[0], wanted, solved[1])


def pose_from_corners(
    obj: np.ndarray, img: np.ndarray, K: np.ndarray, dist: np.ndarray | None, flags: int
) -> tuple[np.ndarray, float] | None:
    """(4x4 pose of the object frame in the camera, RMS reprojection px) from matching object
    and image corners: one PnP (`flags`), refined by Levenberg-Marquardt; None if PnP fails."""
    dist = np.zeros(5) if dist is None else np.asarray(dist, dtype=float)
    ok, rvec, tvec = cv2.solvePnP(obj, img, K, dist, flags=flags)
    if not ok:
        return None
    rvec, tvec = cv2.solvePnPRefineLM(obj, img, K, dist, rvec, tvec)
    proj, _ = cv2.projectPoints(obj, rvec, tvec, K, dist)
    err = float(np.sqrt(np.mean(np.sum((proj.reshape(-1, 2) - img) ** 2, axis=1))))
    T = np.eye(4)
    T[:3, :3] = cv2.Rodrigues(rvec)[0]
    T[:3, 3] = tvec.ravel()
    return T, err
