"""The crate's pose from one top-view depth cloud (fruitpack.vision.crate_pose): a refilled crate
put back by hand up to 2.5 cm and 3 deg off, with 15 field apples in it (some at the rim's
height), measured within 3 mm and 0.5 deg in MuJoCo renders through the depth sensor model and
the pipeline's cloud filter; a cloud without the crate is refused."""

import dataclasses

import numpy as np
import pytest

from fruitpack import _core
from fruitpack.sim.realism import cell_for
from fruitpack.sim.scene import sample_scene
from fruitpack.sim.world import SimWorld
from fruitpack.vision.crate_pose import measure_crate
from fruitpack.workcell import crate, load_workcell


def points_world(frame) -> np.ndarray:
    """The frame's cloud as the loop gets it (the C++ CloudRegistration with its defaults,
    fruitpack.yaml's: median, 5 mm voxels, radius outliers), in the world (the sim's true
    camera pose)."""
    points, _ = _core.CloudRegistration().process(frame.depth, frame.intrinsics.K)
    T = frame.camera_pose
    return np.asarray(points) @ T[:3, :3].T + T[:3, 3]


def top_view_cloud(seed: int, offset, view: str = "top") -> tuple[np.ndarray, np.ndarray]:
    """The cloud from `view` of a settled field scene whose crate is `offset` (dx, dy, dyaw) from
    workcell.yaml's, and the crate's true centre."""
    scene = sample_scene("apple", 15, seed, realism="field")
    cell = dataclasses.replace(cell_for("field", "apple", 15, seed), crate_offset=np.asarray(offset, float))
    centre = (cell.crate_transform() @ np.array([*crate().center_xy, 0.0, 1.0]))[:2]
    world = SimWorld(scene, cell=cell)
    try:
        world.settle()
        v = load_workcell()["views"][view]
        world.set_view_camera(v["eye"], v["target"], "top_view")
        return points_world(world.render("top_view", rng=np.random.default_rng(seed))), centre
    finally:
        world.close()


def test_a_crate_put_back_by_hand_is_measured_within_3_mm_and_half_a_degree():
    nominal = crate()
    rng = np.random.default_rng(32)
    worst_mm = worst_deg = 0.0
    for seed in range(5100, 5106):
        off = np.array([*rng.uniform(-0.025, 0.025, 2), np.radians(rng.uniform(-3.0, 3.0))])
        points, true_centre = top_view_cloud(seed, off)
        fit = measure_crate(points, nominal)
        worst_mm = max(worst_mm, 1e3 * np.linalg.norm(fit.center_xy - true_centre))
        worst_deg = max(worst_deg, abs(np.degrees(fit.yaw - off[2])))
        assert fit.wall_share > 0.5 and fit.outside_share < 0.1, fit
    assert worst_mm < 3.0 and worst_deg < 0.5, f"worst {worst_mm:.1f} mm, {worst_deg:.2f} deg"


def test_a_cloud_without_the_crate_is_refused():
    with pytest.raises(ValueError, match="no crate found"):
        measure_crate(top_view_cloud(5200, [0.0, 0.0, 0.0], view="tray")[0], crate())
