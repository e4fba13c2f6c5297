"""Eye-in-hand calibration from (base -> flange, camera -> board) pairs: the sample set's
checks, OpenCV's calibrateHandEye, the residual, and the calibration YAML that
fruitpack_description publishes as panda_link8 -> camera_link."""

from __future__ import annotations

import datetime
import itertools
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import cv2
import numpy as np
import yaml

from fruitpack.robot.params import R_LINK_TO_OPTICAL
from fruitpack.robot.transforms import mat_to_quat, rotation_angle_between

METHODS: dict[str, int] = {
    "tsai": cv2.CALIB_HAND_EYE_TSAI,
    "park": cv2.CALIB_HAND_EYE_PARK,
    "horaud": cv2.CALIB_HAND_EYE_HORAUD,
    "andreff": cv2.CALIB_HAND_EYE_ANDREFF,
    "daniilidis": cv2.CALIB_HAND_EYE_DANIILIDIS,
}
MIN_SAMPLES = 3
# A sample set must turn the flange by at least this much between some two samples, about
# axes at least this far apart (rotations about one axis leave the solution underdetermined).
MIN_ROTATION_DEG = 15.0
MIN_AXIS_SPREAD_DEG = 20.0


@dataclass
class HandEyeSample:
    T_base_flange: np.ndarray  # 4x4 panda_link0 -> panda_link8
    T_cam_board: np.ndarray  # 4x4 camera optical frame -> board


@dataclass
class HandEyeResult:
    method: str
    T_flange_optical: np.ndarray  # 4x4 panda_link8 -> camera_color_optical_frame
    samples: int
    residual_mm: float  # RMS spread of the board's pose in the base frame over the samples
    residual_deg: float
    board_in_base: np.ndarray = field(repr=False)  # the board's mean pose in the base frame
    # camera_link -> the optical frame the board was seen in: the sim's and the URDF's fixed
    # rotation by default; on a RealSense the driver's TF, which adds the colour-to-depth
    # extrinsic (set it from TF before writing the calibration).
    T_link_optical: np.ndarray = field(default_factory=lambda: _optical_rotation(), repr=False)

    @property
    def T_flange_link(self) -> np.ndarray:
        """panda_link8 -> camera_link, the frame the calibration YAML holds."""
        return self.T_flange_optical @ np.linalg.inv(self.T_link_optical)


def _optical_rotation() -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = R_LINK_TO_OPTICAL
    return T


class DegenerateSamples(ValueError):
    """The samples cannot determine the transform; the message says why."""


def _rotation_axis_angle(R: np.ndarray):
    rvec = cv2.Rodrigues(R)[0].ravel()
    angle = float(np.linalg.norm(rvec))
    return (rvec / angle if angle > 1e-9 else np.zeros(3)), np.degrees(angle)


def check_samples(
    samples: Sequence[HandEyeSample],
    min_rotation_deg: float = MIN_ROTATION_DEG,
    min_axis_spread_deg: float = MIN_AXIS_SPREAD_DEG,
) -> str:
    """Why the samples are degenerate, or "" when they are fit to solve."""
    if len(samples) < MIN_SAMPLES:
        return f"{len(samples)} sample(s): at least {MIN_SAMPLES} are needed"
    for i, s in enumerate(samples):
        for name, T in (("base -> flange", s.T_base_flange), ("camera -> board", s.T_cam_board)):
            T = np.asarray(T, dtype=float)
            if T.shape != (4, 4) or not np.all(np.isfinite(T)):
                return f"sample {i}: {name} is not a finite 4x4 transform"
            if not np.allclose(T[:3, :3] @ T[:3, :3].T, np.eye(3), atol=1e-6):
                return f"sample {i}: {name} has no rotation matrix"
    axes, largest = [], 0.0
    for a, b in itertools.combinations(samples, 2):
        axis, angle = _rotation_axis_angle(a.T_base_flange[:3, :3].T @ b.T_base_flange[:3, :3])
        largest = max(largest, angle)
        if angle >= min_rotation_deg / 2:
            axes.append(axis)
    if largest < min_rotation_deg:
        return (
            f"degenerate samples: the flange turned at most {largest:.1f} deg between two samples "
            f"(need {min_rotation_deg:.0f}); tilt the camera more between poses"
        )
    spread = max(
        (np.degrees(np.arccos(np.clip(abs(float(u @ v)), 0.0, 1.0))) for u, v in itertools.combinations(axes, 2)),
        default=0.0,
    )
    if spread < min_axis_spread_deg:
        return (
            f"degenerate samples: the flange turned about one axis only (axes within {spread:.1f} deg, "
            f"need {min_axis_spread_deg:.0f}); tilt the camera about different axes between poses"
        )
    return ""


def _mean_pose(Ts: Sequence[np.ndarray]) -> np.ndarray:
    Ts = np.asarray(Ts)
    u, _, vt = np.linalg.svd(np.sum(Ts[:, :3, :3], axis=0))
    T = np.eye(4)
    T[:3, :3] = u @ np.diag([1, 1, np.linalg.det(u @ vt)]) @ vt
    T[:3, 3] = Ts[:, :3, 3].mean(axis=0)
    return T


def solve_hand_eye(samples: Sequence[HandEyeSample], method: str = "tsai", **check) -> HandEyeResult:
    """panda_link8 -> camera optical frame by OpenCV's calibrateHandEye. Raises DegenerateSamples
    (with the reason) for sets that cannot determine it, ValueError for an unknown method."""
    if method not in METHODS:
        raise ValueError(f"unknown method '{method}': one of {', '.join(METHODS)}")
    why = check_samples(samples, **check)
    if why:
        raise DegenerateSamples(why)
    R_g2b = [s.T_base_flange[:3, :3] for s in samples]
    t_g2b = [s.T_base_flange[:3, 3].reshape(3, 1) for s in samples]
    R_t2c = [s.T_cam_board[:3, :3] for s in samples]
    t_t2c = [s.T_cam_board[:3, 3].reshape(3, 1) for s in samples]
    R, t = cv2.calibrateHandEye(R_g2b, t_g2b, R_t2c, t_t2c, method=METHODS[method])
    X = np.eye(4)
    X[:3, :3] = R
    X[:3, 3] = np.asarray(t).ravel()
    if not np.all(np.isfinite(X)):
        raise DegenerateSamples(f"{method} found no finite solution for these samples")
    boards = [s.T_base_flange @ X @ s.T_cam_board for s in samples]
    mean = _mean_pose(boards)
    res_mm = float(np.sqrt(np.mean([np.sum((B[:3, 3] - mean[:3, 3]) ** 2) for B in boards])) * 1e3)
    res_deg = float(
        np.degrees(np.sqrt(np.mean([rotation_angle_between(B[:3, :3], mean[:3, :3]) ** 2 for B in boards])))
    )
    return HandEyeResult(method, X, len(samples), res_mm, res_deg, mean)


def transform_error(T: np.ndarray, T_true: np.ndarray):
    """(translation error in mm, rotation error in degrees) of T against T_true."""
    return (
        float(np.linalg.norm(T[:3, 3] - T_true[:3, 3]) * 1e3),
        float(np.degrees(rotation_angle_between(T[:3, :3], T_true[:3, :3]))),
    )


def calibration_yaml(result: HandEyeResult) -> dict:
    T = result.T_flange_link
    return {
        "parent_frame": "panda_link8",
        "child_frame": "camera_link",
        "translation": [float(v) for v in T[:3, 3]],
        "rotation": [float(v) for v in mat_to_quat(T[:3, :3])[[1, 2, 3, 0]]],  # x y z w
        "method": result.method,
        "samples": result.samples,
        "residual_mm": round(result.residual_mm, 3),
        "residual_deg": round(result.residual_deg, 4),
        "date": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
    }


def write_calibration(result: HandEyeResult, path: Path) -> Path:
    """The calibration YAML (the shape of fruitpack_description's hand_eye_calibration.yaml)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    header = (
        "# Hand-eye calibration written by `fruitpack calibrate-handeye`: pose of camera_link in\n"
        "# panda_link8. Load it with roslaunch's hand_eye_calibration:=<this file>.\n"
    )
    path.write_text(header + yaml.safe_dump(calibration_yaml(result), sort_keys=False))
    return path
