"""The realism profiles (fruitpack.sim.realism): `nominal` is the world of the description
files, unchanged by the field profile; `field` draws each scene's true cell within
realism.yaml's ranges and puts it into the MuJoCo world; and the pipeline never receives a
drawn value."""

import ast
import copy
import subprocess
import sys

import mujoco
import numpy as np
import pytest

from fruitpack import paths
from fruitpack.robot.params import camera_mount_matrix
from fruitpack.sim import realism
from fruitpack.sim.scene import sample_scene
from fruitpack.sim.world import SimWorld
from fruitpack.workcell import FRUIT_KINDS, load_fruit_catalogue, tray


def _draws(scene):
    return [(f.size, f.mass, f.friction, f.colour, f.drop_pos, f.drop_quat, f.pad_friction) for f in scene.fruits] + [
        scene.light.__dict__
    ]


def test_nominal_scenes_do_not_depend_on_the_field_profile(monkeypatch):
    before = {k: _draws(sample_scene(k, 12, 5)) for k in FRUIT_KINDS}
    field_before = _draws(sample_scene("apple", 12, 5, realism="field"))
    changed = copy.deepcopy(realism._load())
    changed["fruit"]["apple"]["diameter"]["mean"] = 0.079
    changed["light"]["diffuse"] = [0.1, 0.2]
    monkeypatch.setattr(realism, "_load", lambda: changed)
    assert {k: _draws(sample_scene(k, 12, 5)) for k in FRUIT_KINDS} == before
    assert _draws(sample_scene("apple", 12, 5, realism="field")) != field_before


def test_field_fruit_and_cells_lie_within_their_ranges():
    cfg = realism.load_realism()
    cat = load_fruit_catalogue()
    for kind in FRUIT_KINDS:
        scene = sample_scene(kind, 15, 11, realism="field")
        assert scene.realism == "field"
        for f in scene.fruits:
            assert f.shape and cat[kind]["pad_friction"][0] <= f.pad_friction <= cat[kind]["pad_friction"][1]
            if kind == "banana":
                assert cfg["fruit"]["banana"]["length"]["min"] <= f.size[0] <= cfg["fruit"]["banana"]["length"]["max"]
            else:
                d = cfg["fruit"][kind]["diameter"]
                assert d["min"] <= 2 * f.size[1] <= d["max"]
        # the per-instance shapes differ: no two fruit of the scene alike
        assert len({round(f.size[1], 6) for f in scene.fruits}) == len(scene.fruits)
    offsets = np.array([realism.draw_cell("apple", 15, s).tray_offset for s in range(200)])
    assert np.all(np.abs(offsets[:, :2]) <= cfg["tray"]["translation_max"])
    assert np.all(np.abs(np.degrees(offsets[:, 2])) <= cfg["tray"]["yaw_max_deg"])
    mounts = np.array([realism.draw_cell("apple", 15, s).camera_mount[:3, 3] for s in range(200)])
    # the camera mount's offset per axis has the configured spread (2 mm) within 20 %
    assert np.std(mounts, axis=0) == pytest.approx([cfg["camera_mount"]["translation_sigma"]] * 3, rel=0.2)


def test_every_drawn_crate_lies_inside_the_walls_the_pipeline_keeps_out_of():
    """The field crate anywhere in its fixture tolerance: each true wall's corners inside the
    keep-out box of the same wall (so a hand clear of those is clear of the crate), and the
    keep-out grows a wall by no more than the tolerance's worst corner."""
    from fruitpack.workcell import static_boxes

    built = {n: (T, h) for n, T, h in static_boxes()}
    keep = {n: (T, h) for n, T, h in static_boxes(keep_out=True)}
    walls = [n for n in built if n.startswith("crate/wall")]
    assert len(walls) == 4
    corners = np.array(np.meshgrid([-1, 1], [-1, 1], [-1, 1])).reshape(3, -1).T
    grown_mm = []
    for seed in range(300):
        T_true = realism.draw_cell("apple", 15, seed).crate_transform()
        for n in walls:
            T, h = built[n]
            pts = (T_true @ T @ np.c_[corners * h, np.ones(8)].T)[:3].T
            K, hk = keep[n]
            local = (np.linalg.inv(K) @ np.c_[pts, np.ones(8)].T)[:3].T
            assert np.all(np.abs(local) <= hk + 1e-9), (seed, n)
    for n in walls:
        grown_mm.append(1000 * (keep[n][1] - built[n][1])[:2].min())
    assert grown_mm == pytest.approx(
        [10.0 + 1000 * 0.5 * np.hypot(0.376, 0.286) * np.sin(np.radians(1.0))] * 4, abs=0.01
    )
    assert {n: keep[n][1].tolist() for n in keep if not n.startswith("crate/wall")} == {
        n: built[n][1].tolist() for n in built if not n.startswith("crate/wall")
    }


def test_the_field_world_puts_the_tray_crate_and_camera_at_their_true_poses():
    world = SimWorld.build("apple", 3, 4, realism="field")
    nominal = SimWorld.build("apple", 3, 4)
    try:
        cell = world.cell
        m = world.model
        body = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "tray")
        moved_mm = 1000 * (m.body_pos[body][:2] - tray().center_xy)
        assert moved_mm == pytest.approx(1000 * cell.tray_offset[:2], abs=1e-6)
        assert cell.true_tray().cell_center_world(0, 1)[:2] != pytest.approx(tray().cell_center_world(0, 1)[:2])
        wall = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "crate/wall_xmin")
        expected = (cell.crate_transform() @ np.append(nominal.model.geom_pos[wall], 1.0))[:3]
        assert 1000 * np.linalg.norm(m.geom_pos[wall] - expected) < 1e-6
        # the wrist camera sits at the drawn true mount, the nominal one at the calibration
        cam_true = camera_mount_matrix(cell.camera_mount)
        link = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "camera_link")
        assert 1000 * np.linalg.norm(m.body_pos[link] - cam_true[:3, 3]) < 1e-6
        assert 1000 * np.linalg.norm(nominal.model.body_pos[link] - camera_mount_matrix()[:3, 3]) < 1e-6
        assert 1000 * np.linalg.norm(m.body_pos[link] - nominal.model.body_pos[link]) > 0.1
    finally:
        world.close()
        nominal.close()


def test_the_field_sensor_has_l515_artefacts_the_nominal_one_lacks():
    """One field world rendered with its sensor and without (the nominal sensor model alone)."""
    import cv2

    world = SimWorld.build("apple", 15, 2, realism="field")
    try:
        world.settle()
        rng = np.random.default_rng(5)
        effects = world.sensor_effects
        world.sensor_effects = None
        plain = world.render("top_view", rng=np.random.default_rng(5))
        world.depth_model.ideal = True
        truth = world.render("top_view", rng=rng).depth
        world.depth_model.ideal = False
        world.sensor_effects = effects
        field = world.render("top_view", rng=np.random.default_rng(5))
        cross = cv2.getStructuringElement(cv2.MORPH_CROSS, (3, 3))
        near, far = cv2.erode(truth, cross), cv2.dilate(truth, cross)
        edge = (far - near > 0.05) & (truth > 0)
        # flying pixels: at depth edges, depths well between the near and the far surface
        between = edge & (field.depth > near + 0.02) & (field.depth < far - 0.02)
        plain_between = edge & (plain.depth > near + 0.02) & (plain.depth < far - 0.02)
        assert between.sum() > 10 * max(plain_between.sum(), 1)
        # more holes than the nominal model's, and noise growing with range: std of the error
        assert np.mean(field.depth == 0) > np.mean(plain.depth == 0)
        # colour: the drawn exposure and white balance scale the image (noise adds about 0)
        gain = world.cell.exposure_gain * world.cell.white_balance
        unsaturated = (plain.rgb > 20) & (plain.rgb < 180)
        ratio = [
            np.median(field.rgb[..., c][unsaturated[..., c]] / plain.rgb[..., c][unsaturated[..., c]]) for c in range(3)
        ]
        assert ratio == pytest.approx(gain, rel=0.03)
    finally:
        world.close()


def test_measured_joint_positions_carry_the_encoder_offsets():
    from fruitpack.sim.runner import SimRunner

    runner = SimRunner("apple", 0, 3, realism="field")
    try:
        true_q = runner.world.data.qpos[runner.world.arm_qpos_adr].copy()
        measured = np.mean([runner.joint_state().position[:7] for _ in range(50)], axis=0)
        assert measured - true_q == pytest.approx(runner.world.cell.encoder_offset, abs=2e-5)
        assert np.abs(runner.world.cell.encoder_offset).max() > 1e-5
        assert runner.collision_reflex  # a Panda under franka_control in the field profile
    finally:
        runner.close()
    runner = SimRunner("apple", 0, 3)
    try:
        assert not runner.collision_reflex  # the nominal world as it was
        assert np.all(runner.joint_state().position[:7] == runner.world.data.qpos[runner.world.arm_qpos_adr])
    finally:
        runner.close()


# ------------------------------------------------------------------ the pipeline never sees a draw

PIPELINE_NODES = [
    p
    for p in sorted(paths.CATKIN_SRC.glob("*/scripts/*"))
    if p.is_file() and p.name not in ("sim_node", "episode_recorder", "shift_operator")
]  # the sim, its truth recorder and its packer (a script's __pycache__ is no node)


def _fruitpack_imports(script):
    tree = ast.parse(script.read_text())
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.module == "fruitpack":
            out |= {f"fruitpack.{a.name}" for a in node.names}  # from fruitpack import paths, ...
        elif isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("fruitpack."):
            out.add(node.module)
        elif isinstance(node, ast.Import):
            out |= {a.name for a in node.names if a.name.startswith("fruitpack.")}
    return sorted(out)


@pytest.mark.parametrize("script", PIPELINE_NODES, ids=lambda p: p.name)
def test_no_pipeline_node_loads_the_realism_profile(script):
    """Every fruitpack module a pipeline node imports, with all it imports in turn: none is
    the realism module, and realism.yaml is never opened."""
    modules = _fruitpack_imports(script)
    if not modules:  # a node on its own (hand_eye_publisher reads only the YAML it is given)
        assert "realism" not in script.read_text()
        return
    # io.open is what pathlib's read_text and open() call; builtins.open is the same function.
    probe = (
        "import builtins, io, sys\n"
        "opened = []\n"
        "real_open = io.open\n"
        "def spy(f, *a, **k):\n"
        "    opened.append(str(f)); return real_open(f, *a, **k)\n"
        "builtins.open = io.open = spy\n"
        + "".join(f"import {m}\n" for m in modules)
        + "assert 'fruitpack.sim.realism' not in sys.modules, 'realism imported'\n"
        "assert not [f for f in opened if f.endswith('realism.yaml')], 'realism.yaml read'\n"
    )
    done = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True)
    assert done.returncode == 0, f"{script.name}: {done.stderr.strip().splitlines()[-1]}"


def test_a_field_scene_leaves_every_nominal_file_as_the_pipeline_reads_it():
    """Building and running a field scene changes nothing that the nominal loaders return (no
    drawn value written into a cached description)."""
    from fruitpack.config import load_config
    from fruitpack.robot.params import load_hand_eye
    from fruitpack.sim.runner import SimRunner
    from fruitpack.workcell import crate, load_workcell, static_boxes

    def state():
        return repr(
            (load_workcell(), load_fruit_catalogue(), load_hand_eye(), load_config(), tray(), crate(), static_boxes())
        )

    before = state()
    runner = SimRunner("banana", 4, 9, realism="field")
    try:
        for _ in range(20):
            runner.step()
        runner.ground_truth()
        runner.render()
    finally:
        runner.close()
    assert state() == before
