"""The tray grid from the two markers: cell poses against the simulation's truth from ten
camera poses, occupancy over random fills, and a hidden marker."""

import numpy as np
import pytest

from fruitpack.robot.transforms import rotation_angle_between
from fruitpack.sim.scene import sample_scene
from fruitpack.sim.world import SimWorld
from fruitpack.vision.grid import GridDetector
from fruitpack.workcell import tray


def filled_tray_world(cells, seed):
    """A scene whose fruit are dropped into the given tray cells (and none in the crate)."""
    spec = sample_scene("apple", len(cells), seed)
    t = tray()
    for f, (r, c) in zip(spec.fruits, cells):
        f.drop_pos = list(t.cell_center_world(r, c) + [0, 0, max(f.size) + 0.01])
    world = SimWorld(spec)
    world.settle()
    return world


@pytest.fixture(scope="module")
def detector():
    return GridDetector()


def test_cell_poses_within_3_mm_mean_6_mm_max_and_2_degrees_from_ten_views(detector):
    t = tray()
    world = SimWorld.build("apple", 0, 0)
    rng = np.random.default_rng(3)
    centre = t.pose()[:3, 3]
    errors, angles = [], []
    for _ in range(10):
        eye = centre + [rng.uniform(-0.06, 0.06), rng.uniform(-0.06, 0.06), rng.uniform(0.40, 0.58)]
        world.set_view_camera(eye, centre + [rng.uniform(-0.03, 0.03), rng.uniform(-0.03, 0.03), 0.0], "tray_view")
        frame = world.render("tray_view")  # colour and aligned depth through the sensor model
        result = detector.detect(frame.rgb, frame.intrinsics.K, depth=frame.depth)
        assert result.found, result.status
        for (r, c), T_cam in zip(result.cells, result.cell_poses_cam):
            T_world = frame.camera_pose @ T_cam
            truth = t.pose().copy()
            truth[:3, 3] = t.cell_center_world(r, c)
            errors.append(np.linalg.norm(T_world[:3, 3] - truth[:3, 3]))
            angles.append(np.degrees(rotation_angle_between(T_world[:3, :3], truth[:3, :3])))
    world.close()
    assert len(errors) == 10 * len(t.fruit_cells())
    assert np.mean(errors) < 0.003, f"mean cell error {np.mean(errors) * 1000:.2f} mm"
    assert np.max(errors) < 0.006, f"max cell error {np.max(errors) * 1000:.2f} mm"
    assert np.max(angles) < 2.0, f"max cell rotation error {np.max(angles):.2f} deg"


def test_occupancy_is_right_for_every_cell_in_20_random_fills(detector):
    t = tray()
    cells = t.fruit_cells()
    rng = np.random.default_rng(7)
    wrong = []
    for fill in range(20):
        n = int(rng.integers(0, len(cells) + 1))
        chosen = [cells[i] for i in rng.choice(len(cells), size=n, replace=False)]
        world = filled_tray_world(chosen, seed=fill)
        frame = world.render("tray_view")
        result = detector.detect(frame.rgb, frame.intrinsics.K)
        assert result.found, result.status
        for cell, occ in zip(result.cells, result.occupied):
            if occ != (cell in chosen):
                wrong.append((fill, cell, occ))
        world.close()
    assert not wrong, f"wrong cells (fill, cell, said occupied): {wrong}"


def test_a_hidden_marker_gives_no_grid_and_says_why(detector):
    world = SimWorld.build("apple", 0, 0)
    frame = world.render("tray_view")
    world.close()
    rgb = frame.rgb.copy()
    t = tray()
    # Paint over the first marker's cell area with the plate colour.
    result = detector.detect(rgb, frame.intrinsics.K)
    assert result.found
    mid = t.marker_cells[0][2]
    from fruitpack.vision.markers import detect_markers

    c = detect_markers(rgb)[mid]
    x0, y0 = np.floor(c.min(axis=0)).astype(int) - 6
    x1, y1 = np.ceil(c.max(axis=0)).astype(int) + 6
    rgb[y0:y1, x0:x1] = rgb[y1 + 10, x1 + 10]
    hidden = detector.detect(rgb, frame.intrinsics.K)
    assert not hidden.found and str(mid) in hidden.status
    assert not detector.detect(np.zeros((0, 0, 3), np.uint8), frame.intrinsics.K).found
