"""The inspection's geometry with the sim's own labels as the detector (unit tier, MuJoCo): the
station holds the fruit as the grasp would, the crops and skin map find the drawn defects at
their size and side, and a fruit seen from the crate and the station shows most of its skin."""

import numpy as np
import pytest

from fruitpack.grading.crops import CROP, crop_box, crop_labels, detector_input, paste_classes
from fruitpack.grading.skin_map import SkinMap
from fruitpack.sim.inspection import R_STATION, fruit_views, hold, inspection_cameras
from fruitpack.sim.scene import sample_scene
from fruitpack.sim.world import SimWorld


def _oracle_map(world, fruit, views, radius):
    m = SkinMap(radius)
    for v in views:
        own = np.where(v.frame.instances == fruit + 1, world.skin_labels(v.frame), 0)
        box = crop_box(v.frame.intrinsics.K, v.frame.camera_pose, v.centre, radius)
        m.add_view(
            paste_classes(crop_labels(own, box), box, own.shape),
            v.frame.intrinsics.K,
            v.frame.camera_pose,
            v.centre,
            v.R_world_hand,
        )
    return m


@pytest.fixture(scope="module")
def crate_of_marked_apples():
    """A field crate of apples, each with a 24 mm rot spot on a random side."""
    rng = np.random.default_rng(5)
    scene = sample_scene("apple", 8, 41, realism="field")
    for f in scene.fruits:
        d = rng.normal(size=3)
        f.defects = [
            {"kind": "rot", "direction": list(d / np.linalg.norm(d)), "diameter": 0.024, "rgb": [0.42, 0.27, 0.12]}
        ]
    world = SimWorld(scene, robot="free_hand")
    world.settle()
    return scene, world


def test_the_station_holds_the_fruit_turned_only_by_the_grasps_yaw(crate_of_marked_apples):
    from fruitpack.robot.transforms import quaternion_to_matrix
    from fruitpack.sim.inspection import park_hand, top_down_grasp

    _, world = crate_of_marked_apples
    w, x, y, z = world.fruit_quats()[0]
    R_crate = quaternion_to_matrix([x, y, z, w])
    lay = world.fruit_positions()[0]
    saved = world.data.qpos.copy()
    hold(world, 0, 0.7)
    # As MuJoCo has the fruit now (its pose read back from the simulation, not hold's answer):
    # in the hand's frame it is as it was grasped, and its up stays up.
    w, x, y, z = world.fruit_quats()[0]
    R_held = quaternion_to_matrix([x, y, z, w])
    assert np.allclose(R_STATION.T @ R_held, top_down_grasp(0.7).T @ R_crate, atol=1e-6)
    assert np.allclose(R_held[2, :], R_crate[2, :], atol=1e-6)  # turned about the vertical only
    frames = [world.render(c) for c in inspection_cameras()]
    assert all((f.instances == 1).sum() > 5000 for f in frames)  # each camera sees it well
    world.data.qpos[:] = saved
    park_hand(world)  # forward too: the next test reads the fruit where it lay
    assert np.allclose(world.fruit_positions()[0], lay)


def test_the_skin_map_finds_each_spot_at_its_size_and_side(crate_of_marked_apples):
    scene, world = crate_of_marked_apples
    rng = np.random.default_rng(2)
    found_at, diameters, coverage = [], [], []
    for i, f in enumerate(scene.fruits):
        if not world.inside_crate()[i]:
            continue
        yaw = float(rng.uniform(-np.pi / 2, np.pi / 2))
        views, radius = fruit_views(world, i, yaw)
        m = _oracle_map(world, i, views, radius)
        coverage.append(m.coverage())
        rot = [d for d in m.defects() if d.kind == "rot"]
        if not rot:
            continue  # the spot lay where no view saw it
        biggest = max(rot, key=lambda d: d.diameter)
        # The truth's direction in the hand's frame: the fruit's body frame through the grasp.
        from fruitpack.robot.transforms import quaternion_to_matrix
        from fruitpack.sim.inspection import top_down_grasp

        w, x, y, z = world.fruit_quats()[i]
        R_hand_body = top_down_grasp(yaw).T @ quaternion_to_matrix([x, y, z, w])
        truth = R_hand_body @ np.asarray(f.defects[0]["direction"])
        found_at.append(np.degrees(np.arccos(np.clip(np.dot(biggest.direction, truth), -1, 1))))
        diameters.append(biggest.diameter)
    assert 0.7 < np.median(coverage) < 0.97, coverage
    assert len(found_at) >= 5, found_at  # most spots lie where a view sees them
    assert np.median(found_at) < 12.0, found_at
    assert np.median(diameters) == pytest.approx(0.024, rel=0.25), diameters
    print(f"coverage {np.round(coverage, 2)}, found {np.round(found_at, 1)} deg, {np.round(diameters, 4)} m")


def test_crops_follow_the_projection_and_paste_back():
    K = np.array([[460.0, 0, 319.5], [0, 460.0, 239.5], [0, 0, 1]])
    T = np.eye(4)
    box = crop_box(K, T, [0.0, 0.0, 0.4], 0.035)
    r_px = 460.0 * 0.035 / np.sqrt(0.4**2 - 0.035**2)
    assert box.centre_rc == pytest.approx((239.5, 319.5))
    assert box.radius_px == pytest.approx(r_px)
    x = detector_input(np.full((480, 640, 3), 200, np.uint8), box)
    assert x.shape == (4, CROP, CROP)
    disc_share = x[3].mean()
    assert disc_share == pytest.approx(np.pi / (4 * 1.3**2), rel=0.05)  # the disc in its padded square
    classes = np.zeros((CROP, CROP), np.int8)
    classes[40:56, 40:56] = 3
    full = paste_classes(classes, box, (480, 640))
    rows, cols = np.nonzero(full == 3)
    assert rows.mean() == pytest.approx(box.row + 48 * box.side / CROP, abs=1.0)
    assert crop_box(K, T, [0.0, 0.0, -0.4], 0.035) is None  # behind the camera
