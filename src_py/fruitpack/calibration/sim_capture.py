"""Hand-eye samples in the simulation: camera poses looking at the board from varied tilts
and rolls, the arm put there by IK (planned with the nominal mount, as a lab would), the
wrist camera rendered, and the board observed. The sim's true mount may differ from the
nominal by an offset; that is what calibration recovers."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from fruitpack import _core, paths
from fruitpack.calibration.board import BOARD_THICKNESS, CalibrationBoard, observe_board
from fruitpack.calibration.handeye import HandEyeSample
from fruitpack.robot.ik import solve_ik
from fruitpack.robot.params import R_LINK_TO_OPTICAL, camera_mount_matrix, load_robot_params
from fruitpack.robot.transforms import look_at_matrix, rot_z

DISTANCE_M = (0.32, 0.48)  # camera to board centre
TILT_DEG = (5.0, 35.0)  # optical axis from the vertical
ROLL_DEG = 40.0  # about the optical axis, either way, from the crate views' roll
POSES_PER_SAMPLE = 4  # generated views per wanted sample (some are out of reach)


def nominal_flange_to_optical() -> np.ndarray:
    T = camera_mount_matrix()
    T[:3, :3] = T[:3, :3] @ R_LINK_TO_OPTICAL
    return T


def sample_camera_poses(n: int, seed: int, board: CalibrationBoard | None = None) -> list[np.ndarray]:
    """n optical-frame poses in world looking at (near) the board's centre."""
    board = board or CalibrationBoard.from_config()
    rng = np.random.default_rng(seed)
    centre = board.world_pose(BOARD_THICKNESS)[:3, 3]
    poses = []
    for _ in range(n):
        d = rng.uniform(*DISTANCE_M)
        tilt = np.radians(rng.uniform(*TILT_DEG))
        azimuth = rng.uniform(0, 2 * np.pi)
        eye = centre + d * np.array([np.sin(tilt) * np.cos(azimuth), np.sin(tilt) * np.sin(azimuth), np.cos(tilt)])
        target = centre + np.append(rng.uniform(-0.02, 0.02, 2), 0.0)
        T = np.eye(4)
        T[:3, :3] = look_at_matrix(eye, target) @ rot_z(np.radians(rng.uniform(-ROLL_DEG, ROLL_DEG)))
        T[:3, 3] = eye
        poses.append(T)
    return poses


@dataclass
class SimCapture:
    samples: list[HandEyeSample]
    tried: int
    unreachable: int
    board_unseen: int
    reprojection_px: list[float]


def capture_sim_samples(
    world,
    n: int,
    seed: int,
    board: CalibrationBoard | None = None,
    collision: Callable[[np.ndarray], object] | None = None,
    progress: Callable[[str], None] | None = None,
    max_tries: int = POSES_PER_SAMPLE,
) -> SimCapture:
    """n samples from `world` (a SimWorld built with calibration_board=True): each pose's IK
    from the ready pose, refused if it does not converge or (with `collision`) collides; the
    flange pose read from the kinematics at the joint angles, as TF would give it."""
    board = board or CalibrationBoard.from_config()
    kin = _core.RobotKinematics(paths.URDF_PATH.read_text(), "panda_link0", "panda_link8")
    X = nominal_flange_to_optical()
    ready = load_robot_params().ready_pose
    K = world.intrinsics.K
    out = SimCapture([], 0, 0, 0, [])
    for T_cam in sample_camera_poses(n * max_tries, seed, board):
        if len(out.samples) == n:
            break
        out.tried += 1
        q, ok = solve_ik(kin, T_cam @ np.linalg.inv(X), ready)
        if not ok or (collision is not None and collision(q) is not None):
            out.unreachable += 1
            continue
        world.reset_robot(q)
        obs = observe_board(world.render("wrist", with_instances=False).rgb, K, board=board)
        if obs is None:
            out.board_unseen += 1
            continue
        out.samples.append(HandEyeSample(kin.forward(q), obs.T_cam_board))
        out.reprojection_px.append(obs.reprojection_px)
        if progress:
            progress(
                f"sample {len(out.samples):2d}/{n}: {len(obs.ids)} markers, reprojection {obs.reprojection_px:.2f} px"
            )
    return out
