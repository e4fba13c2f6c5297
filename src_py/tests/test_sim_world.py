"""The simulated workcell: settled clutter, reproducibility, the depth camera, the tray markers."""

import json
import subprocess
import sys

import mujoco
import numpy as np
import pytest

from fruitpack.sim.camera import DepthModel
from fruitpack.sim.scene import sample_scene
from fruitpack.sim.world import SimWorld
from fruitpack.vision.markers import detect_markers, solve_tray_pose
from fruitpack.workcell import FRUIT_KINDS, tray


@pytest.mark.parametrize("fruit", FRUIT_KINDS)
def test_fifteen_fruit_settle_inside_the_crate_without_interpenetrating(fruit):
    for seed in range(5):
        world = SimWorld.build(fruit, 15, seed)
        result = world.settle()
        assert result["settled"], f"{fruit} seed {seed}: still moving at {result['max_speed_mm_s']:.2f} mm/s"
        assert result["max_speed_mm_s"] < 1.0
        assert world.inside_crate().all(), f"{fruit} seed {seed}: fruit outside the crate"
        assert world.max_penetration() < 0.002, f"{fruit} seed {seed}: penetration over 2 mm"


def test_fifteen_apples_make_more_than_one_layer_and_touch_the_walls():
    world = SimWorld.build("apple", 15, 3)
    world.settle()
    z = world.fruit_positions()[:, 2]
    radii = np.array([f.size[2] for f in world.scene.fruits])
    on_floor = z - radii < 0.008 + 0.005
    assert on_floor.sum() < 15 and (~on_floor).sum() >= 2  # a second layer
    walls = {
        mujoco.mj_name2id(world.model, mujoco.mjtObj.mjOBJ_GEOM, f"crate/wall_{s}")
        for s in ("xmin", "xmax", "ymin", "ymax")
    }
    touching_wall = {
        world._geom_to_fruit[c.geom1 if c.geom2 in walls else c.geom2]
        for c in (world.data.contact[k] for k in range(world.data.ncon))
        if c.geom1 in walls or c.geom2 in walls
    }
    assert len(touching_wall) >= 3


def _share_at_a_wall(layout, seeds, within=0.006):
    """Share of settled fruit whose side (centre minus half width) is within `within` of a wall."""
    from fruitpack.workcell import crate

    lo, hi = crate().inner_bounds()
    near = []
    for seed in seeds:
        world = SimWorld.build("apple", 8, seed, layout=layout)
        world.settle()
        assert world.scene.layout == layout and world.inside_crate().all()
        p = world.fruit_positions()[:, :2]
        r = np.array([f.size[1] for f in world.scene.fruits])
        gap = np.minimum(np.minimum(p[:, 0] - lo[0], hi[0] - p[:, 0]), np.minimum(p[:, 1] - lo[1], hi[1] - p[:, 1])) - r
        near.extend(gap < within)
    return float(np.mean(near))


def test_the_walls_layout_puts_the_fruit_against_the_crate_walls():
    """Scenes for the target policy's wall case: every fruit dropped against a wall, and after
    settling at least 65 % still within 6 mm of one (fruit landing on a neighbour roll off
    it; 69 % in the 36 x 27 x 10 cm crate, 80 % or more in the former 30 x 22 x 15 cm one);
    clearly more than the random layout."""
    walls, random = _share_at_a_wall("walls", (4, 5)), _share_at_a_wall("random", (4, 5))
    print(f"within 6 mm of a wall: walls layout {walls:.0%}, random {random:.0%}")
    assert walls >= 0.65 and walls > random + 0.3
    with pytest.raises(ValueError, match="layout"):
        sample_scene("apple", 3, 0, layout="spiral")


def test_the_corners_layout_puts_the_fruit_into_the_crate_corners():
    """The nudge's case: one apple dropped into each of two corners stays within 6 mm of both
    walls of its corner after settling (seeds 2 and 3 draw two different corners)."""
    from fruitpack.workcell import crate

    lo, hi = crate().inner_bounds()
    for seed in (2, 3):
        world = SimWorld.build("apple", 2, seed, layout="corners")
        world.settle()
        p = world.fruit_positions()[:, :2]
        r = np.array([f.size[1] for f in world.scene.fruits])[:, None]
        gaps = np.minimum(p - lo[:2], hi[:2] - p) - r  # (fruit, axis) to the nearer wall
        print(seed, np.round(gaps * 1000, 1))
        assert np.all(gaps < 0.006), gaps


def _settled_positions(fruit, seed):
    world = SimWorld.build(fruit, 10, seed)
    world.settle()
    return world.fruit_positions()


def test_same_seed_same_scene_in_one_process_and_across_processes():
    a = _settled_positions("orange", 2)
    b = _settled_positions("orange", 2)
    assert np.max(np.abs(a - b)) < 1e-9
    code = (
        "import json; from fruitpack.sim.world import SimWorld\n"
        "w = SimWorld.build('orange', 10, 2); w.settle(); print(json.dumps(w.fruit_positions().tolist()))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, check=True)
    c = np.array(json.loads(out.stdout.strip().splitlines()[-1]))
    assert np.max(np.abs(a - c)) < 1e-9
    assert np.max(np.abs(a - _settled_positions("orange", 3))) > 1e-3  # another seed, another scene


def test_scene_sampling_rejects_bad_requests():
    with pytest.raises(ValueError, match="unknown fruit"):
        sample_scene("durian", 3, 0)
    with pytest.raises(ValueError, match="count"):
        sample_scene("apple", -1, 0)


@pytest.fixture(scope="module")
def settled_apples():
    world = SimWorld.build("apple", 15, 3, ideal_depth=True)
    world.settle()
    yield world
    world.close()


def _ray_points(world, frame, pixels):
    K, T = frame.intrinsics, frame.camera_pose
    out = []
    geom = np.zeros(1, np.int32)
    for u, v in pixels:
        d = T[:3, :3] @ np.array([(u - K.cx) / K.fx, (v - K.cy) / K.fy, 1.0])
        d /= np.linalg.norm(d)
        dist = mujoco.mj_ray(world.model, world.data, T[:3, 3], d, None, 1, -1, geom)
        out.append(T[:3, 3] + d * dist)
    return np.array(out)


def _backproject(frame, pixels):
    K, T = frame.intrinsics, frame.camera_pose
    pts = []
    for u, v in pixels:
        z = frame.depth[v, u]
        pts.append(T[:3, :3] @ (np.array([(u - K.cx) / K.fx, (v - K.cy) / K.fy, 1.0]) * z) + T[:3, 3])
    return np.array(pts)


def test_ideal_depth_backprojects_onto_the_ray_hits(settled_apples):
    frame = settled_apples.render("top_view")
    rng = np.random.default_rng(1)
    pixels = [(int(rng.integers(640)), int(rng.integers(480))) for _ in range(200)]
    err = np.linalg.norm(_backproject(frame, pixels) - _ray_points(settled_apples, frame, pixels), axis=1)
    assert np.median(err) < 1e-3, f"median error {np.median(err) * 1000:.3f} mm"


def test_sensor_model_statistics_match_its_parameters(settled_apples):
    model = DepthModel.from_config()
    rng = np.random.default_rng(5)
    ideal = settled_apples.render("top_view").depth
    noisy = model.apply(ideal, rng)
    valid = (ideal > 0) & (noisy > 0)
    residual = (noisy - ideal)[valid] / model.sigma(ideal[valid])
    assert abs(residual.mean()) < 0.02 and abs(residual.std() - 1.0) < 0.02
    edges = model.edge_mask(ideal) & (ideal > 0)
    flat = ~model.edge_mask(ideal) & (ideal > 0)
    assert abs((noisy[edges] == 0).mean() - model.edge_dropout) < 0.05
    assert abs((noisy[flat] == 0).mean() - model.random_dropout) < 0.002
    near = ideal.copy()
    near[:100] = 0.2  # nearer than the sensor's minimum
    assert np.all(model.apply(near, rng)[:100] == 0)


def test_both_tray_markers_found_and_tray_pose_within_5mm_and_1deg():
    world = SimWorld.build("apple", 0, 0)
    frame = world.render("tray_view")  # 0.5 m above the tray
    world.close()
    corners = detect_markers(frame.rgb)
    t = tray()
    assert sorted(corners) == sorted(mid for _, _, mid in t.marker_cells)
    est = solve_tray_pose(corners, frame.intrinsics.K)
    assert est is not None
    T_world_tray = frame.camera_pose @ est.T_cam_tray
    truth = t.pose()
    pos_err = np.linalg.norm(T_world_tray[:3, 3] - truth[:3, 3])
    cos = (np.trace(T_world_tray[:3, :3].T @ truth[:3, :3]) - 1) / 2
    ang_err = np.degrees(np.arccos(np.clip(cos, -1, 1)))
    assert pos_err < 0.005, f"tray position error {pos_err * 1000:.2f} mm"
    assert ang_err < 1.0, f"tray rotation error {ang_err:.2f} deg"


def test_a_hidden_marker_gives_no_tray_pose():
    world = SimWorld.build("apple", 0, 0)
    frame = world.render("tray_view")
    world.close()
    corners = detect_markers(frame.rgb)
    corners.pop(min(corners))
    assert solve_tray_pose(corners, frame.intrinsics.K) is None
