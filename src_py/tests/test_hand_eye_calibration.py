"""Hand-eye calibration in the simulation: a camera mount perturbed from the nominal one is
recovered from 15 rendered board views (fruitpack.calibration), degenerate sample sets are
refused with a reason, and the YAML written is the one the launch files and the sim read."""

import cv2
import numpy as np
import pytest

from fruitpack.calibration.board import BOARD_THICKNESS, CalibrationBoard, observe_board
from fruitpack.calibration.handeye import (
    DegenerateSamples,
    HandEyeSample,
    check_samples,
    solve_hand_eye,
    transform_error,
    write_calibration,
)
from fruitpack.calibration.sim_capture import capture_sim_samples, nominal_flange_to_optical
from fruitpack.motion import make_motion_planner
from fruitpack.robot.params import R_LINK_TO_OPTICAL, camera_mount_matrix, load_hand_eye
from fruitpack.robot.transforms import mount_offset_matrix, quaternion_to_matrix
from fruitpack.sim.world import SimWorld

MOUNT_OFFSET = [0.006, -0.004, 0.005, 0.025, -0.02, 0.03]


def mount_offset():
    """The sim's true mount: 8.8 mm and 2.5 degrees from the nominal calibration (calibration.launch's default)."""
    return mount_offset_matrix(MOUNT_OFFSET)


def true_flange_to_optical(offset):
    T = camera_mount_matrix(offset)
    T[:3, :3] = T[:3, :3] @ R_LINK_TO_OPTICAL
    return T


@pytest.fixture(scope="module")
def capture():
    world = SimWorld.build("apple", 0, 0, true_mount_offset=mount_offset(), calibration_board=True)
    planner = make_motion_planner()
    cap = capture_sim_samples(world, 15, seed=3, collision=lambda q: planner.collision(q, 0.08))
    yield world, cap
    world.close()


def test_the_board_is_seen_where_it_lies(capture):
    world, cap = capture
    assert len(cap.samples) == 15 and cap.board_unseen == 0
    assert max(cap.reprojection_px) < 0.5
    # with the true mount the board's pose in world is where the sim put it
    T_true = true_flange_to_optical(mount_offset())
    for s in cap.samples[:5]:
        board_in_world = s.T_base_flange @ T_true @ s.T_cam_board
        mm, deg = transform_error(board_in_world, CalibrationBoard.from_config().world_pose(BOARD_THICKNESS))
        assert mm < 1.0 and deg < 0.3


@pytest.mark.parametrize("method", ["tsai", "park", "daniilidis"])
def test_fifteen_samples_recover_the_perturbed_mount(capture, method):
    _, cap = capture
    truth = true_flange_to_optical(mount_offset())
    nominal_mm, nominal_deg = transform_error(nominal_flange_to_optical(), truth)
    assert nominal_mm > 8 and nominal_deg > 2  # what calibration has to find
    result = solve_hand_eye(cap.samples, method)
    mm, deg = transform_error(result.T_flange_optical, truth)
    assert mm < 2.0 and deg < 0.5, (mm, deg)
    assert result.residual_mm < 1.0 and result.residual_deg < 0.2


def _samples_turning(axes_deg, about=None):
    """Samples whose flange turns by the given angles (about one axis if `about`), the board
    seen consistently through an arbitrary mount."""
    X = nominal_flange_to_optical()
    board = np.eye(4)
    board[:3, 3] = [0.5, 0.0, 0.0]
    out = []
    rng = np.random.default_rng(0)
    for k, angle in enumerate(axes_deg):
        axis = np.asarray(about if about is not None else rng.normal(size=3), dtype=float)
        axis /= np.linalg.norm(axis)
        F = np.eye(4)
        F[:3, :3] = cv2.Rodrigues(axis * np.radians(angle))[0]
        F[:3, 3] = [0.4 + 0.02 * k, 0.01 * k, 0.4]
        out.append(HandEyeSample(F, np.linalg.inv(F @ X) @ board))
    return out


def test_degenerate_sample_sets_are_refused_with_a_reason():
    assert "at least 3" in check_samples(_samples_turning([0, 10]))
    with pytest.raises(DegenerateSamples, match=r"turned at most \d\.\d deg between two samples \(need 15\)"):
        solve_hand_eye(_samples_turning([0, 2, 4, 1, 3]))
    with pytest.raises(DegenerateSamples, match="about one axis only"):
        solve_hand_eye(_samples_turning([0, 20, 40, 60], about=[0, 0, 1]))
    bad = _samples_turning([0, 20, 40, 60])
    bad[2].T_cam_board = bad[2].T_cam_board.copy()
    bad[2].T_cam_board[0, 3] = np.nan
    assert "sample 2: camera -> board is not a finite" in check_samples(bad)
    with pytest.raises(ValueError, match="unknown method 'lenz'"):
        solve_hand_eye(_samples_turning([0, 20, 40, 60]), "lenz")
    # the same poses turned about varied axes solve exactly
    result = solve_hand_eye(_samples_turning([0, 20, 40, 60]))
    assert transform_error(result.T_flange_optical, nominal_flange_to_optical())[0] < 1e-3


def test_the_written_yaml_is_the_mount_it_found(capture, tmp_path):
    _, cap = capture
    result = solve_hand_eye(cap.samples, "tsai")
    cal = load_hand_eye(write_calibration(result, tmp_path / "hand_eye.yaml"))
    assert (cal["parent_frame"], cal["child_frame"], cal["method"], cal["samples"]) == (
        "panda_link8",
        "camera_link",
        "tsai",
        15,
    )
    T = np.eye(4)
    T[:3, :3] = quaternion_to_matrix(cal["rotation"])
    T[:3, 3] = cal["translation"]
    np.testing.assert_allclose(T, result.T_flange_link, atol=1e-9)
    mm, deg = transform_error(T, camera_mount_matrix(mount_offset()))
    assert mm < 2.0 and deg < 0.5


def test_too_few_markers_are_no_observation(capture):
    world, _ = capture
    image = world.render("wrist", with_instances=False).rgb
    assert observe_board(image, world.intrinsics.K) is not None  # the last sample's view
    assert observe_board(np.zeros_like(image), world.intrinsics.K) is None
