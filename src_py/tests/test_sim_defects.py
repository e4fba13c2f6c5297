"""The field profile's skin defects (unit tier): the draws' shares and sizes against
realism.yaml, reproducibility per stream, the patch's geometry on the skin, and a rendered
defect: seen from above at its size when on top, unseen underneath, no physics either way."""

import numpy as np
import pytest

from fruitpack.grading import load_standard
from fruitpack.sim.defects import CAP_HEIGHT, PATCH_DEPTH, draw_defects, patch_vertices, surface_distance
from fruitpack.sim.fruit_shapes import round_fruit_vertices
from fruitpack.sim.realism import load_realism
from fruitpack.stats import wilson_interval

SKIN = [0.75, 0.08, 0.08]


@pytest.fixture(scope="module")
def apple_cfg():
    return load_realism()["defects"]["apple"]


def test_shares_and_sizes_follow_the_yaml(apple_cfg):
    rng = np.random.default_rng(7)
    n = 20000
    carried = {k: 0 for k in apple_cfg}
    for _ in range(n):
        defects, colours = draw_defects(apple_cfg, SKIN, rng)
        assert len(colours) == len(defects)
        for kind in {d.kind for d in defects}:
            carried[kind] += 1
        for d in defects:
            lo, hi = apple_cfg[d.kind]["diameter"]
            assert lo <= d.diameter <= hi
    for kind, c in apple_cfg.items():
        low, high = wilson_interval(carried[kind], n)
        assert low <= c["share"] <= high, (kind, carried[kind] / n)


def test_every_grade_occurs_and_rejects_are_a_few_percent(apple_cfg):
    standard = load_standard("apple")
    rng = np.random.default_rng(11)
    grades = [standard.grade(draw_defects(apple_cfg, SKIN, rng)[0]) for _ in range(5000)]
    share = {g: grades.count(g) / len(grades) for g in standard.grades}
    assert all(share[g] > 0 for g in standard.grades), share
    # Rot alone rejects 5 %; bruises and scars past serious damage add a few more.
    assert 0.05 < share["reject"] < 0.15, share


def test_draws_repeat_per_stream(apple_cfg):
    a = [draw_defects(apple_cfg, SKIN, np.random.default_rng(3)) for _ in range(2)]
    assert a[0] == a[1]
    assert draw_defects(None, SKIN, np.random.default_rng(3)) == ([], [])


def test_bruise_colour_is_the_skin_darkened(apple_cfg):
    rng = np.random.default_rng(0)
    for _ in range(200):
        defects, colours = draw_defects(apple_cfg, SKIN, rng)
        for d, c in zip(defects, colours):
            if d.kind == "bruise":
                assert np.all(np.asarray(c) <= np.maximum(SKIN, apple_cfg["bruise"]["colour"]) + 1e-9)
                assert sum(c) < sum(SKIN)


@pytest.mark.parametrize("diameter", [0.0064, 0.02, 0.035])
def test_the_patch_lies_on_the_skin_it_covers(diameter):
    v = round_fruit_vertices([0.036, 0.035, 0.032], 5, 0.04, 0.3, 0.12)  # lobed, its poles flat
    d = np.array([0.2, 0.1, 0.97])
    d /= np.linalg.norm(d)
    patch = patch_vertices(d, diameter, vertices=v)
    u = patch / np.linalg.norm(patch, axis=1, keepdims=True)
    skin = surface_distance(u, vertices=v)
    lift = np.linalg.norm(patch, axis=1) - skin
    n = len(patch) // 2
    assert np.allclose(lift[:n], CAP_HEIGHT) and np.allclose(lift[n:], -PATCH_DEPTH)
    # Its outer points reach the defect's angular radius and no farther.
    spread = np.degrees(np.arccos(np.clip(u[:n] @ d, -1, 1))).max()
    centre = surface_distance(d, vertices=v)[0]
    assert spread == pytest.approx(np.degrees(diameter / (2 * centre)), rel=1e-6)


def test_surface_distance_of_a_mesh_matches_its_ellipsoid():
    half = [0.036, 0.035, 0.032]
    v = round_fruit_vertices(half)
    for d in ([0, 0, 1], [1, 0, 0], [0.6, 0.0, 0.8]):
        d = np.asarray(d, float) / np.linalg.norm(d)
        # The hull of 162 points lies inside the ellipsoid, within a few percent.
        assert surface_distance(d, vertices=v)[0] == pytest.approx(surface_distance(d, half_axes=half)[0], rel=0.03)
    assert surface_distance([0, 0, 1], half_axes=half)[0] == pytest.approx(0.032)


# ------------------------------------------------------------------ in the simulated scene


def test_field_apples_carry_defects_of_their_own_stream_and_nominal_ones_none(monkeypatch):
    from fruitpack.sim import scene as scene_module
    from fruitpack.sim.scene import sample_scene

    field = sample_scene("apple", 40, 100, realism="field")
    again = sample_scene("apple", 40, 100, realism="field")
    assert [f.defects for f in field.fruits] == [f.defects for f in again.fruits]
    assert sum(bool(f.defects) for f in field.fruits) >= 1
    assert not any(f.defects for f in sample_scene("apple", 40, 100).fruits)
    assert not any(f.defects for f in sample_scene("orange", 15, 100, realism="field").fruits)  # not graded
    # Without the defects section every other draw of the field scene is what it was.
    bare = {k: v for k, v in load_realism().items() if k != "defects"}
    monkeypatch.setattr(scene_module, "load_realism", lambda: bare)
    plain = sample_scene("apple", 40, 100, realism="field")
    for a, b in zip(field.fruits, plain.fruits):
        assert (a.size, a.mass, a.shape, a.drop_pos, a.colour) == (b.size, b.mass, b.shape, b.drop_pos, b.colour)
        assert not b.defects


def _apple_at_rest(seed=5):
    from fruitpack.robot.transforms import quaternion_to_matrix
    from fruitpack.sim.scene import sample_scene
    from fruitpack.sim.world import SimWorld

    scene = sample_scene("apple", 1, seed, realism="field")
    scene.fruits[0].defects = []
    world = SimWorld(scene, ideal_depth=True)
    assert world.settle()["settled"]
    pos, (w, x, y, z) = world.fruit_positions()[0], world.fruit_quats()[0]
    R = quaternion_to_matrix([x, y, z, w])
    f = scene.fruits[0]
    f.drop_pos, f.drop_quat, f.at_rest = [float(v) for v in pos], [float(v) for v in (w, x, y, z)], True
    return scene, world, pos, R


def _top_render(scene, cell, pos):
    from fruitpack.sim.world import SimWorld

    world = SimWorld(scene, ideal_depth=True, cell=cell)
    eye = np.asarray(pos) + [0.0, 0.0, 0.30]
    world.set_view_camera(eye, pos)
    frame = world.render("top_view")
    return world, frame


@pytest.mark.parametrize("diameter", [0.012, 0.025])
def test_a_defect_on_top_is_seen_from_above_at_its_size(diameter):
    scene, settled, pos, R = _apple_at_rest()
    _, clean = _top_render(scene, settled.cell, pos)
    up = R.T @ [0.0, 0.0, 1.0]
    scene.fruits[0].defects = [
        {"kind": "bruise", "direction": list(up), "diameter": diameter, "rgb": [0.3, 0.18, 0.08]}
    ]
    world, marked = _top_render(scene, settled.cell, pos)
    changed = np.abs(marked.rgb.astype(int) - clean.rgb.astype(int)).sum(axis=2) > 40
    assert np.all(marked.instances[changed] == 1)  # the patch is the fruit's in the instance mask
    top = pos[2] + scene.fruits[0].size[2]
    z = 0.30 - (top - pos[2])
    expected = np.pi * (diameter / 2) ** 2 * (world.intrinsics.fx / z) ** 2
    assert changed.sum() == pytest.approx(expected, rel=0.35), (changed.sum(), expected)
    # Round: its pixels fill most of their bounding box's inscribed circle.
    rows, cols = np.nonzero(changed)
    span = max(rows.ptp(), cols.ptp()) + 1
    assert changed.sum() > 0.6 * np.pi * (span / 2) ** 2


def test_a_defect_underneath_is_not_seen_and_changes_no_physics():
    scene, settled, pos, R = _apple_at_rest()
    _, clean = _top_render(scene, settled.cell, pos)
    down = R.T @ [0.0, 0.0, -1.0]
    scene.fruits[0].defects = [{"kind": "rot", "direction": list(down), "diameter": 0.03, "rgb": [0.42, 0.27, 0.12]}]
    world, marked = _top_render(scene, settled.cell, pos)
    assert np.array_equal(marked.rgb, clean.rgb)
    fruit = world.fruit_body_ids[0]
    assert world.model.body_mass[fruit] == pytest.approx(settled.model.body_mass[settled.fruit_body_ids[0]])
    world.settle(max_time=1.0)
    names = {world.model.geom(world.data.contact[k].geom1).name for k in range(world.data.ncon)}
    names |= {world.model.geom(world.data.contact[k].geom2).name for k in range(world.data.ncon)}
    assert not any("defect" in n for n in names)
    assert np.linalg.norm(world.fruit_positions()[0] - pos) < 0.001  # it lies as it lay


def test_the_truth_grades_a_fruit_and_tells_its_best_side_from_its_pose():
    from fruitpack.sim.defects import graded_truth
    from fruitpack.sim.scene import sample_scene

    f = sample_scene("apple", 1, 3, realism="field").fruits[0]
    f.defects = [{"kind": "bruise", "direction": [0.0, 0.0, 1.0], "diameter": 0.024, "rgb": [0.3, 0.2, 0.1]}]
    upright = graded_truth(f, [1.0, 0.0, 0.0, 0.0])
    assert upright == {"grade": "utility", "reject": False, "best_side_up": False}
    flipped = graded_truth(f, [0.0, 1.0, 0.0, 0.0])  # turned 180 deg about x: the bruise underneath
    assert flipped["best_side_up"]
    f.defects.append({"kind": "rot", "direction": [1.0, 0.0, 0.0], "diameter": 0.01, "rgb": [0.4, 0.3, 0.1]})
    assert graded_truth(f, [1.0, 0.0, 0.0, 0.0])["reject"]
    assert graded_truth(sample_scene("orange", 1, 3, realism="field").fruits[0], [1.0, 0, 0, 0]) is None
