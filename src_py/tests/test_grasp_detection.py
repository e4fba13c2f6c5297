"""The grasp detector's choice of target: fruit outside the crate (one already placed in the
tray, seen from an oblique view) are never grasped, however exposed."""

import numpy as np

from fruitpack.grasping.detection import GraspDetector, crate_pick_region
from fruitpack.grasping.settings import GraspingSettings
from fruitpack.workcell import crate

SETTINGS = GraspingSettings.from_config()


def detector(pick_region="crate", **changes):
    """The geometric generator with fruitpack.yaml's settings, the named ones changed."""
    region = crate_pick_region(crate()) if pick_region == "crate" else pick_region
    return GraspDetector(SETTINGS.changed(**changes), region, "geometric")


K = np.array([[300.0, 0.0, 320.0], [0.0, 300.0, 240.0], [0.0, 0.0, 1.0]])
# A camera 0.9 m above the table between crate and tray, looking straight down: optical z =
# world -z, x = world -y.
T_WORLD_CAM = np.eye(4)
T_WORLD_CAM[:3, :3] = np.array([[0.0, -1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])
T_WORLD_CAM[:3, 3] = [0.45, 0.0, 0.9]


def fruit_points(centre_world, radius, rng, n=1500):
    """The upper half of a sphere (what a camera above sees) and a patch of floor under it, in
    the camera frame."""
    d = rng.normal(size=(n, 3))
    d[:, 2] = np.abs(d[:, 2])
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    sphere = np.asarray(centre_world) + radius * d
    xy = rng.uniform(-2.5 * radius, 2.5 * radius, size=(n, 2))
    floor = np.column_stack(
        [centre_world[0] + xy[:, 0], centre_world[1] + xy[:, 1], np.full(n, centre_world[2] - radius)]
    )
    floor = floor[np.linalg.norm(xy, axis=1) > 1.1 * radius]
    R, t = T_WORLD_CAM[:3, :3], T_WORLD_CAM[:3, 3]
    return (sphere - t) @ R, (floor - t) @ R


def paint(instances, points, label):
    import cv2

    u = np.round(K[0, 0] * points[:, 0] / points[:, 2] + K[0, 2]).astype(int)
    v = np.round(K[1, 1] * points[:, 1] / points[:, 2] + K[1, 2]).astype(int)
    ok = (u >= 0) & (u < instances.shape[1]) & (v >= 0) & (v < instances.shape[0])
    instances[v[ok], u[ok]] = label
    # close the gaps between projected points
    mask = cv2.dilate((instances == label).astype(np.uint8), np.ones((3, 3), np.uint8))
    instances[mask > 0] = label


def test_a_fruit_in_the_tray_is_not_a_target_however_exposed():
    rng = np.random.default_rng(0)
    lo, hi = crate().inner_bounds()
    in_crate = [(lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, lo[2] + 0.035]
    in_tray = [0.45, 0.27, 0.06]  # a placed apple (tray centre), bigger in the image
    crate_fruit, crate_floor = fruit_points(in_crate, 0.035, rng)
    tray_fruit, tray_floor = fruit_points(in_tray, 0.045, rng)
    points = np.vstack([crate_fruit, crate_floor, tray_fruit, tray_floor])
    instances = np.zeros((480, 640), np.uint8)
    paint(instances, tray_fruit, 1)
    paint(instances, crate_fruit, 2)
    assert (instances == 1).sum() > (instances == 2).sum() > 200, "the tray fruit is the more exposed"

    det0 = detector()
    chosen = det0.detect(points, K, instances, 0, T_WORLD_CAM)
    assert chosen.success and chosen.target_id == 2, chosen.message
    refused = det0.detect(points, K, instances, 1, T_WORLD_CAM)
    assert not refused.success and "outside the crate" in refused.message
    import re

    x, y = map(float, re.search(r"x (-?[\d.]+), y (-?[\d.]+)", refused.message).groups())
    assert np.hypot(x - in_tray[0], y - in_tray[1]) < 0.01, "the centre it names is the tray fruit's"
    # The tray fruit does not take one of the max_targets places: with one place, the crate's.
    assert detector(target_candidates=1).detect(points, K, instances, 0, T_WORLD_CAM).target_id == 2
    only_tray = np.where(instances == 1, 1, 0).astype(np.uint8)
    none = det0.detect(points, K, only_tray, 0, T_WORLD_CAM)
    assert not none.success and none.message == "the segmentation found no fruit in the crate"
    # (the picking loop takes "found no fruit" for nothing graspable: the next view, not a failure)
    # Without a pick region the tray fruit is a target like any other (the check is what refuses it).
    anywhere = detector(pick_region=None).detect(points, K, instances, 1, T_WORLD_CAM)
    assert "outside the crate" not in anywhere.message


def banana_points(centre_world, radius, length, rng, n=3000):
    """The upper half of a horizontal cylinder along world x lying on the crate floor, and the
    floor around it, in the camera frame."""
    x = rng.uniform(-length / 2, length / 2, n)
    a = rng.uniform(0.0, np.pi, n)
    body = np.column_stack(
        [centre_world[0] + x, centre_world[1] + radius * np.cos(a), centre_world[2] + radius * np.sin(a)]
    )
    xy = rng.uniform([-length / 2 - 0.03, -3 * radius], [length / 2 + 0.03, 3 * radius], size=(n, 2))
    floor = np.column_stack(
        [centre_world[0] + xy[:, 0], centre_world[1] + xy[:, 1], np.full(n, centre_world[2] - radius)]
    )
    floor = floor[np.abs(xy[:, 1]) > 1.1 * radius]
    R, t = T_WORLD_CAM[:3, :3], T_WORLD_CAM[:3, 3]
    return (body - t) @ R, (floor - t) @ R


def test_a_banana_flat_on_the_crate_floor_is_grasped_once_its_grasps_may_back_off_the_floor():
    from fruitpack.grasping.scoring import workcell_hits

    rng = np.random.default_rng(1)
    lo, hi = crate().inner_bounds()
    radius = 0.017
    centre = [(lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, lo[2] + radius]  # lo[2]: the floor's top
    body, floor = banana_points(centre, radius, 0.16, rng)
    points = np.vstack([body, floor])
    instances = np.zeros((480, 640), np.uint8)
    paint(instances, body, 1)

    # Grasped at its middle the fingertips reach into the floor: nearly every candidate is removed.
    as_generated = detector(workcell_back_off=0.0).detect(points, K, instances, 1, T_WORLD_CAM)
    det = detector(workcell_back_off=0.01).detect(points, K, instances, 1, T_WORLD_CAM)
    assert det.success, det.message
    kept_before = len(as_generated.selection.grasps) if as_generated.selection is not None else 0
    assert as_generated.selection.removed_workcell > 0.8 * as_generated.candidates, as_generated.message
    # (4 times as many against the crate as built; twice against the walls grown by the crate's
    # placement tolerance, which also remove tilted hands near a wall.)
    assert len(det.selection.grasps) >= 2 * max(kept_before, 1), (as_generated.message, det.message)
    assert det.selection.grasps.info["backed_off"] >= len(det.selection.grasps) - kept_before  # each extra one moved
    grasps = det.selection.grasps
    world = np.einsum("ij,njk->nik", T_WORLD_CAM, grasps.poses)
    assert not workcell_hits(world, grasps.widths, SETTINGS.selection.approach_back).any()
    best = world[0]
    tip, top = best[:3, 3] + 0.02 * best[:3, 2], best[:3, 3] - 0.02 * best[:3, 2]  # the 40 mm pad's ends
    # The pads still span the banana's widest part (its centre height), the tips above the floor.
    assert lo[2] < tip[2] <= centre[2] <= top[2]
    assert abs(best[1, 3] - centre[1]) < 0.01, "closes across the banana"
    assert best[2, 2] < -0.9, "from above"


def test_the_indexed_cloud_counts_what_the_scorer_counts_and_follows_a_new_cloud():
    """CloudCounts indexes a cloud once and scores many candidate sets on it: the counts equal
    the scorer's on the raw points, and a new array is indexed anew."""
    from fruitpack.grasping.registry import make_generator
    from fruitpack.grasping.scoring import CloudCounts, make_scorer

    rng = np.random.default_rng(4)
    apple, floor = fruit_points([0.45, 0.05, 0.10], 0.04, rng)
    neighbour, _ = fruit_points([0.45, 0.135, 0.10], 0.04, rng)
    points = np.vstack([apple, neighbour, floor])
    flags = np.arange(len(points)) < len(apple)
    grasps = make_generator("geometric").generate(points, flags, T_WORLD_CAM)
    assert len(grasps) > 20
    raw = make_scorer().score(grasps.poses, grasps.widths, points.astype(np.float32), flags.astype(np.uint8))
    counts = CloudCounts()
    assert np.array_equal(counts(grasps, points, flags), raw)
    assert raw[:, 0].max() > 0 and (raw[:, 0] == 0).any()  # the neighbour blocks some, not all
    # the same cloud without the neighbour, a new array: fewer body points, indexed anew
    alone = np.vstack([apple, floor])
    assert counts(grasps, alone, np.arange(len(alone)) < len(apple))[:, 0].sum() < raw[:, 0].sum()
