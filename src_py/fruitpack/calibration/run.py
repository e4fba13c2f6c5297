"""`fruitpack calibrate-handeye`: in the in-process simulation (`--sim`), or through a running
hand_eye_calibrator node (its move_to_next / take_sample / compute / save services)."""

from __future__ import annotations

import sys
from pathlib import Path

import cv2
import numpy as np

from fruitpack.calibration.board import CalibrationBoard
from fruitpack.calibration.handeye import HandEyeResult, solve_hand_eye, transform_error, write_calibration
from fruitpack.calibration.sim_capture import capture_sim_samples, nominal_flange_to_optical
from fruitpack.robot.params import R_LINK_TO_OPTICAL, camera_mount_matrix
from fruitpack.robot.transforms import mount_offset_matrix

NODE = "/hand_eye_calibrator"


def mount_offset(values=None, seed: int = 0) -> np.ndarray:
    """4x4 from (x y z m, roll pitch yaw rad), or a random one of a few mm and degrees."""
    if values is None:
        rng = np.random.default_rng(seed)
        values = [*rng.uniform(-0.006, 0.006, 3), *np.radians(rng.uniform(-2.0, 2.0, 3))]
    return mount_offset_matrix(values)


def _log(line: str):
    print(line, file=sys.stderr, flush=True)


def _result_dict(result: HandEyeResult, yaml_path: Path) -> dict:
    return {
        "method": result.method,
        "samples": result.samples,
        "residual_mm": result.residual_mm,
        "residual_deg": result.residual_deg,
        "yaml": str(yaml_path),
        "translation": [float(v) for v in result.T_flange_link[:3, 3]],
    }


def draw_check(image: np.ndarray, K: np.ndarray, board: CalibrationBoard, predictions) -> np.ndarray:
    """The board's outline where each (name, T_cam_board, BGR colour) puts it, on the image."""
    out = cv2.cvtColor(image, cv2.COLOR_RGB2BGR)
    w, h = board.size / 2
    outline = np.array([[-w, h, 0], [w, h, 0], [w, -h, 0], [-w, -h, 0]], dtype=float)
    for k, (name, T, colour) in enumerate(predictions):
        px, _ = cv2.projectPoints(outline, cv2.Rodrigues(T[:3, :3])[0], T[:3, 3], K, np.zeros(5))
        cv2.polylines(out, [np.round(px.reshape(-1, 2)).astype(np.int32)], True, colour, 1, cv2.LINE_AA)
        cv2.putText(out, name, (10, 22 + 20 * k), cv2.FONT_HERSHEY_SIMPLEX, 0.55, colour, 1, cv2.LINE_AA)
    return out


def calibrate_in_sim(args) -> dict:
    from fruitpack.motion import make_motion_planner
    from fruitpack.sim.world import SimWorld

    offset = mount_offset(args.mount_offset, args.seed)
    board = CalibrationBoard.from_config()
    world = SimWorld.build("apple", 0, 0, true_mount_offset=offset, calibration_board=True)
    planner = make_motion_planner()
    try:
        cap = capture_sim_samples(world, args.samples, args.seed, board, lambda q: planner.collision(q, 0.08), _log)
        _log(
            f"{cap.tried} poses tried: {cap.unreachable} unreachable or in collision, "
            f"{cap.board_unseen} with too few markers seen"
        )
        result = solve_hand_eye(cap.samples, args.method)
        truth = camera_mount_matrix(offset)
        truth[:3, :3] = truth[:3, :3] @ R_LINK_TO_OPTICAL
        out = _result_dict(result, write_calibration(result, args.out))
        out["translation_error_mm"], out["rotation_error_deg"] = transform_error(result.T_flange_optical, truth)
        out["nominal_translation_error_mm"], out["nominal_rotation_error_deg"] = transform_error(
            nominal_flange_to_optical(), truth
        )
        # the last sample's view: where the calibrated and the nominal mount put the board
        last = cap.samples[-1]
        image = world.render("wrist", with_instances=False).rgb
        predictions = [
            (
                f"{args.method} calibration",
                np.linalg.inv(last.T_base_flange @ result.T_flange_optical) @ result.board_in_base,
                (0, 200, 0),
            ),
            (
                "nominal mount",
                np.linalg.inv(last.T_base_flange @ nominal_flange_to_optical()) @ result.board_in_base,
                (0, 0, 230),
            ),
        ]
        png = Path(args.out).with_suffix(".png")
        cv2.imwrite(str(png), draw_check(image, world.intrinsics.K, board, predictions))
        out["image"] = str(png)
        return out
    finally:
        world.close()
