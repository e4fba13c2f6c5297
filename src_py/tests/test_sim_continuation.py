"""A shift's scene changes in MuJoCo (fruitpack.sim.continuation through SimRunner): a swapped
tray lands within the field profile's tolerance with its fruit gone, a refill drops a new
batch into the crate on top of what lies there, and the fruit left stay where they lay."""

import mujoco
import numpy as np
import pytest

from fruitpack.sim.continuation import BATCH_ID_STRIDE, continued_scene, swap_offset
from fruitpack.sim.realism import load_realism
from fruitpack.sim.runner import SimRunner
from fruitpack.sim.runner_records import FruitTruth


def put_on_tray(runner: SimRunner, index: int, cell: tuple[int, int]) -> None:
    """Fruit `index` set down in a tray cell, as a placement would leave it."""
    w = runner.world
    body = w.fruit_body_ids[index]
    adr = w.model.jnt_qposadr[w.model.body_jntadr[body]]
    dof = w.model.jnt_dofadr[w.model.body_jntadr[body]]
    t = w.cell.true_tray()
    p = t.cell_center_world(*cell)
    w.data.qpos[adr : adr + 7] = [p[0], p[1], p[2] + 0.045, 1, 0, 0, 0]
    w.data.qvel[dof : dof + 6] = 0.0
    mujoco.mj_forward(w.model, w.data)
    for _ in range(500):
        mujoco.mj_step(w.model, w.data)


@pytest.fixture(scope="module")
def runner():
    r = SimRunner("apple", 4, 3, realism="field")
    put_on_tray(r, 0, (1, 1))
    put_on_tray(r, 1, (1, 2))
    yield r
    r.close()


def test_a_swapped_tray_is_elsewhere_within_tolerance_and_takes_its_fruit(runner):
    before = {t.id: t for t in runner.ground_truth()}
    assert [before[i].location for i in sorted(before)][:2] == ["tray", "tray"]
    old_tray = runner.world.cell.true_tray()
    mount = runner.world.cell.camera_mount.copy()
    runner.continue_scene(tray_index=1)
    after = {t.id: t for t in runner.ground_truth()}
    assert sorted(after) == [2, 3]  # the tray's two fruit left with it
    for fid in after:
        moved_mm = 1e3 * np.linalg.norm(after[fid].position - before[fid].position)
        assert moved_mm < 5.0, f"fruit {fid} moved {moved_mm:.1f} mm in the swap"
        assert after[fid].location == "crate"
    new_tray = runner.world.cell.true_tray()
    cfg = load_realism()["tray"]
    offset = swap_offset("apple", 4, 3, 1)
    assert np.array_equal(runner.world.cell.tray_offset, offset)
    assert np.all(np.abs(offset[:2]) <= cfg["translation_max"]) and abs(np.degrees(offset[2])) <= cfg["yaw_max_deg"]
    shift_mm = 1e3 * np.linalg.norm(new_tray.center_xy - old_tray.center_xy)
    turn_deg = abs(np.degrees(new_tray.yaw - old_tray.yaw))
    assert shift_mm > 0.5 or turn_deg > 0.1, "the new tray lies exactly where the old one did"
    assert np.array_equal(runner.world.cell.camera_mount, mount)  # the cell stays the cell


def test_a_refill_drops_a_new_batch_into_the_crate_on_what_lies_there(runner):
    before = {t.id: t for t in runner.ground_truth()}
    settle = runner.continue_scene(refill=5, batch_index=1)
    after = {t.id: t for t in runner.ground_truth()}
    new = [BATCH_ID_STRIDE + i for i in range(5)]
    assert sorted(after) == sorted([*before, *new])
    assert all(after[f].location == "crate" for f in after), {f: after[f].location for f in after}
    assert runner.world.max_penetration() < 0.003
    assert settle["settled"], settle
    # The fruit already in the crate may be nudged by the batch falling on them, not thrown.
    for fid in before:
        assert np.linalg.norm(after[fid].position - before[fid].position) < 0.05


def test_the_hand_must_be_empty_and_a_nominal_tray_is_swapped_in_place():
    from fruitpack.sim.scene import sample_scene

    scene = sample_scene("apple", 2, 0)
    truth = [
        FruitTruth(f.id, f.kind, np.array(f.drop_pos), np.array(f.drop_quat), loc)
        for f, loc in zip(scene.fruits, ["gripper", "tray"], strict=True)
    ]
    with pytest.raises(ValueError, match="in the gripper"):
        continued_scene(scene, None, truth, tray_offset=np.zeros(3))
    truth[0].location = "crate"
    with pytest.raises(ValueError, match="swapped in place"):
        continued_scene(scene, None, truth, tray_offset=np.array([0.003, 0.0, 0.0]))
    out, cell = continued_scene(scene, None, truth, tray_offset=np.zeros(3))
    assert cell is None and [f.id for f in out.fruits] == [scene.fruits[0].id] and out.fruits[0].at_rest


def test_a_scene_state_rebuilds_the_scene_where_it_lay(runner, tmp_path):
    """A shift's restart point (written as JSON) gives back every fruit within 1 mm, the tray
    and the cell as they were, and the arm's joints."""
    import json

    from fruitpack.sim.continuation import from_scene_state, runner_state, settled_world

    path = tmp_path / "tray_002.json"
    path.write_text(json.dumps(runner_state(runner, tray=2, batch=1)))
    state = json.loads(path.read_text())
    assert (state["tray"], state["batch"]) == (2, 1)
    scene, cell, q = from_scene_state(state)
    world, settle = settled_world(runner, scene, cell, q)
    try:
        before = {t.id: t.position for t in runner.ground_truth()}
        after = dict(zip([f.id for f in scene.fruits], world.fruit_positions(), strict=True))
        assert sorted(after) == sorted(before)
        worst_mm = max(1e3 * np.linalg.norm(after[f] - before[f]) for f in before)
        assert worst_mm < 1.0, f"a fruit moved {worst_mm:.2f} mm"
        assert np.allclose(cell.tray_offset, runner.world.cell.tray_offset)
        assert np.allclose(cell.camera_mount, runner.world.cell.camera_mount)
        assert np.allclose(world.data.qpos[world.arm_qpos_adr], runner.world.data.qpos[runner.world.arm_qpos_adr])
        assert settle["settled"]
    finally:
        world.close()


def test_a_runner_restored_from_a_restart_point_stands_as_it_was_and_its_clock_runs_on(runner):
    """What the sim node does with ~start_state: the saved scene installed in a new runner, at
    the saved sim time (a resumed shift's journal times run on from it)."""
    from fruitpack.sim.continuation import restore_state, runner_state

    state = runner_state(runner, tray=1, batch=1)
    assert state["t"] > 0.0
    other = SimRunner("apple", 4, 3, realism="field")
    try:
        settle = restore_state(other, state)
        assert settle["settled"]
        assert other.world.data.time == pytest.approx(state["t"])
        before = {t.id: t for t in runner.ground_truth()}
        after = {t.id: t for t in other.ground_truth()}
        assert sorted(after) == sorted(before)
        assert all(after[f].location == before[f].location for f in before)
        worst_mm = max(1e3 * np.linalg.norm(after[f].position - before[f].position) for f in before)
        assert worst_mm < 1.0, f"a fruit moved {worst_mm:.2f} mm"
        assert np.allclose(other.world.cell.tray_offset, runner.world.cell.tray_offset)
    finally:
        other.close()


def test_a_refilled_crate_put_back_elsewhere_takes_its_fruit_with_it():
    """A refill in the field profile puts the crate back by hand (refill_crate_offset, within
    realism.yaml's crate_refill): the fruit left in it keep their place in the crate's frame
    and the new batch lands inside the moved crate."""
    from fruitpack.sim.continuation import refill_crate_offset

    r = SimRunner("apple", 4, 7, realism="field")
    try:
        before = {t.id: r.world.in_crate_frame(t.position) for t in r.ground_truth()}
        old = r.world.cell.crate_offset.copy()
        r.continue_scene(refill=3, batch_index=1)
        new = r.world.cell.crate_offset
        assert np.allclose(new, refill_crate_offset("apple", 4, 7, 1)) and not np.allclose(new, old)
        cfg = load_realism()["crate_refill"]
        assert np.all(np.abs(new[:2]) <= cfg["translation_max"]) and abs(np.degrees(new[2])) <= cfg["yaw_max_deg"]
        after = {t.id: t for t in r.ground_truth()}
        assert all(t.location == "crate" for t in after.values()), {f: t.location for f, t in after.items()}
        for fid, p in before.items():  # in the moved crate's frame the old fruit lie where they lay
            moved_mm = 1e3 * np.linalg.norm(r.world.in_crate_frame(after[fid].position) - p)
            assert moved_mm < 20.0, f"fruit {fid} moved {moved_mm:.1f} mm in the crate"
        assert len(after) == 7
    finally:
        r.close()
