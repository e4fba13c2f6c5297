"""Measuring the crate and the tray (fruitpack.calibration.workcell_measure): poses recovered
from touched corners and detected cells to a fraction of a millimetre, wrong points refused,
and workcell.yaml rewritten with its comments kept."""

import copy
import shutil

import numpy as np
import pytest
import yaml

from fruitpack import paths
from fruitpack.calibration.workcell_measure import (
    CRATE_CORNERS,
    crate_from_corners,
    fit_rigid_2d,
    tray_from_cells,
    write_poses,
)
from fruitpack.workcell import load_workcell, tray

WORKCELL = paths.DESCRIPTION_CONFIG / "workcell.yaml"


def rot(yaw):
    return np.array([[np.cos(yaw), -np.sin(yaw)], [np.sin(yaw), np.cos(yaw)]])


def test_a_rigid_fit_recovers_the_pose_through_millimetre_noise():
    rng = np.random.default_rng(3)
    model = rng.uniform(-0.2, 0.2, (12, 2))
    yaw, t = np.radians(2.0), np.array([0.451, -0.262])
    measured = model @ rot(yaw).T + t + rng.normal(0, 0.001, model.shape)
    fit = fit_rigid_2d(model, measured)
    assert np.linalg.norm(fit.center_xy - t) * 1e3 < 1.0
    assert abs(np.degrees(fit.yaw - yaw)) < 0.3
    assert np.max(fit.residuals_mm) < 4.0


def test_the_crate_from_three_or_four_touched_corners():
    cfg = load_workcell()
    half = np.asarray(cfg["crate"]["inner_size"][:2]) / 2
    true_c, true_yaw = np.array([0.4562, -0.2531]), np.radians(0.6)
    corners = (np.array(CRATE_CORNERS, float) * half) @ rot(true_yaw).T + true_c
    for n in (3, 4):
        fit = crate_from_corners(corners[:n], cfg)
        assert np.linalg.norm(fit.center_xy - true_c) * 1e3 < 0.1
        assert abs(np.degrees(fit.yaw - true_yaw)) < 0.01
    with pytest.raises(ValueError, match="out-of-order"):
        crate_from_corners(corners[[0, 2, 1, 3]], cfg)
    with pytest.raises(ValueError, match="3 or 4"):
        crate_from_corners(corners[:2], cfg)


def test_the_tray_from_its_detected_cells():
    cfg = load_workcell()
    moved = copy.deepcopy(cfg)
    moved["tray"]["center"] = [cfg["tray"]["center"][0] + 0.004, cfg["tray"]["center"][1] - 0.003]
    moved["tray"]["yaw"] = cfg["tray"]["yaw"] + np.radians(1.5)
    t = tray(moved)
    cells = [t.cell_center_world(r, c) for r, c in t.fruit_cells()][1:]  # one cell not seen
    fit = tray_from_cells(cells, cfg)
    assert np.linalg.norm(fit.center_xy - moved["tray"]["center"]) * 1e3 < 0.1
    assert abs(np.degrees(fit.yaw - moved["tray"]["yaw"])) < 0.01
    with pytest.raises(ValueError, match="at least 3"):
        tray_from_cells(cells[:2], cfg)
    far = copy.deepcopy(moved)
    far["tray"]["center"] = [cfg["tray"]["center"][0] + 0.05, cfg["tray"]["center"][1]]  # over half a cell
    t = tray(far)
    with pytest.raises(ValueError):
        tray_from_cells([t.cell_center_world(r, c) for r, c in t.fruit_cells()], cfg)


def test_workcell_yaml_gets_the_poses_and_keeps_its_comments(tmp_path):
    path = tmp_path / "workcell.yaml"
    shutil.copy(WORKCELL, path)
    cfg = load_workcell()
    half = np.asarray(cfg["crate"]["inner_size"][:2]) / 2
    crate = crate_from_corners(np.array(CRATE_CORNERS, float) * half + [0.4512, -0.2633], cfg)
    t = tray(cfg)
    yaw = np.radians(-0.8)
    cells = [(rot(yaw) @ t.cell_center_local(r, c)[:2]) + [0.4471, 0.2725] for r, c in t.fruit_cells()]
    tray_fit = tray_from_cells(cells, cfg)
    write_poses(path, crate, tray_fit)
    after = yaml.safe_load(path.read_text())
    assert after["crate"]["center"] == pytest.approx([0.4512, -0.2633], abs=1e-4)
    assert after["tray"]["center"] == pytest.approx([0.4471, 0.2725], abs=1e-4)
    assert after["tray"]["yaw"] == pytest.approx(yaw, abs=1e-5)
    before = yaml.safe_load(WORKCELL.read_text())
    for key in ("crate", "tray"):
        for k in before[key]:
            if k not in ("center", "yaw"):
                assert after[key][k] == before[key][k], (key, k)
    assert {k: v for k, v in after.items() if k not in ("crate", "tray")} == {
        k: v for k, v in before.items() if k not in ("crate", "tray")
    }
    comments = lambda text: [line.split("#", 1)[1] for line in text.split("\n") if "#" in line]
    assert comments(path.read_text()) == comments(WORKCELL.read_text())
