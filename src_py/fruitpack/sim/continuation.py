"""A scene continued for a shift (issue 32): the tray swapped for an empty one set down a little
elsewhere, the crate refilled with a new batch, everything else where it lay.

The continued scene keeps the running scene's cell (camera mount, crate, encoders, light) and
its fruit's instances (size, mass, friction, shape) at their true poses (`at_rest`); fruit on
a swapped tray leave with it. A refill's fruit are a new seeded scene's, with ids of their own,
dropped from above whatever already lies in the crate."""

from __future__ import annotations

import dataclasses
import json
import os
from pathlib import Path

import numpy as np

from fruitpack.robot.transforms import mat_to_quat, quaternion_to_matrix
from fruitpack.sim.realism import CellDraw, field_rng, load_realism
from fruitpack.sim.scene import FruitSpec, SceneSpec, sample_scene
from fruitpack.workcell import crate

BATCH_ID_STRIDE = 1000  # a refill's fruit ids: batch * stride + i, unique over a shift of < 1000 fruit a batch
DROP_CLEARANCE = 0.01  # m: a refill's lowest fruit starts this far above the highest one left


def swap_offset(fruit: str, count: int, seed: int, tray_index: int) -> np.ndarray:
    """(dx, dy, dyaw rad) of tray `tray_index` of a shift from workcell.yaml's pose: set down by
    hand against the end stops, within the field profile's tray tolerance (realism.yaml), from a
    stream of its own per tray."""
    cfg = load_realism()["tray"]
    rng = field_rng(f"tray_swap_{tray_index}", fruit, count, seed)
    d = cfg["translation_max"]
    return np.array([*rng.uniform(-d, d, 2), np.radians(rng.uniform(-cfg["yaw_max_deg"], cfg["yaw_max_deg"]))])


def refill_crate_offset(fruit: str, count: int, seed: int, batch_index: int) -> np.ndarray:
    """(dx, dy, dyaw rad) from workcell.yaml's pose of the crate put back by hand after refill
    `batch_index`, within the field profile's crate_refill tolerance, from a stream of its own."""
    cfg = load_realism()["crate_refill"]
    rng = field_rng(f"crate_refill_{batch_index}", fruit, count, seed)
    d = cfg["translation_max"]
    return np.array([*rng.uniform(-d, d, 2), np.radians(rng.uniform(-cfg["yaw_max_deg"], cfg["yaw_max_deg"]))])


def continued_scene(
    scene: SceneSpec,
    cell: CellDraw | None,
    truth: list,
    *,
    tray_offset: np.ndarray | None = None,
    batch: SceneSpec | None = None,
    batch_index: int = 0,
    crate_offset: np.ndarray | None = None,
) -> tuple[SceneSpec, CellDraw | None]:
    """The scene to build after a swap (`tray_offset`: the new tray's offset from workcell.yaml)
    and/or a refill (`batch`, numbered `batch_index` >= 1; `crate_offset`: where the refilled
    crate was put back, its fruit moving with it), from the running scene, its cell and its
    truth (sim.runner_records.FruitTruth, in scene order). A fruit in the gripper refuses the
    change: a tray is swapped and a crate refilled with the hand empty."""
    if any(t.location == "gripper" for t in truth):
        raise ValueError("a fruit is in the gripper: swap the tray or refill the crate with the hand empty")
    if batch is not None and batch_index < 1:
        raise ValueError("a refill's batch_index starts at 1 (batch 0 is the first fill)")
    if crate_offset is not None and cell is None:
        raise ValueError("a nominal scene's crate stays in its fixture; a crate put back by hand needs realism field")
    moved = np.eye(4)  # what the crate's own fruit undergo with it
    new_cell = cell
    if crate_offset is not None:
        new_cell = dataclasses.replace(cell, crate_offset=np.asarray(crate_offset, float))
        moved = new_cell.crate_transform() @ np.linalg.inv(cell.crate_transform())
    kept: list[FruitSpec] = []
    for f, t in zip(scene.fruits, truth, strict=True):
        if tray_offset is not None and t.location == "tray":
            continue  # it leaves with the tray
        pos, quat = np.asarray(t.position, float), np.asarray(t.quat_wxyz, float)
        if t.location == "crate" and crate_offset is not None:
            pos = moved[:3, :3] @ pos + moved[:3, 3]
            quat = mat_to_quat(moved[:3, :3] @ quaternion_to_matrix([*quat[1:], quat[0]]))
        kept.append(
            dataclasses.replace(f, drop_pos=[float(v) for v in pos], drop_quat=[float(v) for v in quat], at_rest=True)
        )
    if tray_offset is not None and new_cell is not None:
        new_cell = dataclasses.replace(new_cell, tray_offset=np.asarray(tray_offset, float))
    elif tray_offset is not None and np.any(np.asarray(tray_offset) != 0):
        # The nominal world is workcell.yaml's exactly: its new tray goes where the old one was.
        raise ValueError("a nominal scene's tray is swapped in place (offset 0); a moved tray needs realism field")
    fruits = list(kept)
    if batch is not None:
        top = max((f.drop_pos[2] + f.half_extent[2] for f in kept if dropped_in_crate(f, new_cell)), default=None)
        floor = min(f.drop_pos[2] - f.half_extent[2] for f in batch.fruits) if batch.fruits else 0.0
        lift = 0.0 if top is None else max(0.0, top + DROP_CLEARANCE - floor)
        taken = {f.id for f in kept}
        for i, f in enumerate(batch.fruits):
            fid = batch_index * BATCH_ID_STRIDE + i
            if fid in taken:
                raise ValueError(f"fruit id {fid} of batch {batch_index} is taken")
            p = list(f.drop_pos)
            p[2] += lift
            fruits.append(dataclasses.replace(f, id=fid, drop_pos=p))
    # count stays the shift's first fill: the per-shift streams (a tray's swap, a refill's crate)
    # and the refills' size are keyed on it, as the packer's own reckoning is
    out = dataclasses.replace(scene, fruits=fruits)
    return out, new_cell


def refill_batch(scene: SceneSpec, count: int, batch_index: int) -> SceneSpec:
    """Batch `batch_index` of a shift that started with `scene`: the scene sampler's fruit of
    seed scene.seed + batch_index (a refill is a scene of its own, reproducible per seed)."""
    return sample_scene(scene.fruit, count, scene.seed + batch_index, scene.layout, scene.realism)


def dropped_in_crate(f: FruitSpec, cell: CellDraw | None) -> bool:
    """The fruit's drop position lies inside the crate of `cell` (None: workcell.yaml's)."""
    T = np.eye(4) if cell is None else cell.crate_transform()
    p = np.linalg.inv(T) @ np.append(np.asarray(f.drop_pos, float), 1.0)
    lo, hi = crate().inner_bounds()
    return bool(np.all(p[:2] >= lo[:2]) and np.all(p[:2] <= hi[:2]))


# ------------------------------------------------------------------ a shift's restart points


def scene_state(scene: SceneSpec, cell: CellDraw | None, truth: list, q: np.ndarray, **marks) -> dict:
    """What restarts a shift's tray (its `tray_start`): the running scene continued as it lies
    (every fruit at rest where it is, the tray kept), its cell, the arm's joints, and `marks`
    (the shift's tray and batch numbers)."""
    now, _ = continued_scene(scene, cell, truth)
    cell_fields = None
    if cell is not None:
        cell_fields = {k: np.asarray(v).tolist() if isinstance(v, np.ndarray) else v for k, v in vars(cell).items()}
    return {"scene": now.to_dict(), "cell": cell_fields, "q": [float(v) for v in q], **marks}


def from_scene_state(state: dict) -> tuple[SceneSpec, CellDraw | None, np.ndarray]:
    """The scene, cell and arm joints a scene_state holds."""
    from fruitpack.sim.scene import LightSpec

    d = dict(state["scene"])
    d["fruits"] = [FruitSpec(**f) for f in d["fruits"]]
    d["light"] = LightSpec(**d["light"]) if d.get("light") else None
    cell = None
    if state.get("cell") is not None:
        arrays = {"camera_mount", "tray_offset", "crate_offset", "encoder_offset", "white_balance"}
        cell = CellDraw(**{k: np.asarray(v, float) if k in arrays else v for k, v in state["cell"].items()})
    return SceneSpec(**d), cell, np.asarray(state["q"], float)


def runner_state(runner, **marks) -> dict:
    """A SimRunner's running scene as a restart point (scene_state), with its sim time `t`."""
    w = runner.world
    marks.setdefault("t", float(w.data.time))
    return scene_state(w.scene, w.cell, runner.ground_truth(), w.data.qpos[w.arm_qpos_adr], **marks)


def write_restart_point(state: dict, state_dir) -> Path:
    """`state` written as the next state_NNN.json of `state_dir` (numbered on past those there,
    so a resumed shift adds to them), whole or not at all: a kill leaves the old files only."""
    d = Path(state_dir)
    d.mkdir(parents=True, exist_ok=True)
    path = d / f"state_{len(list(d.glob('state_*.json'))):03d}.json"
    tmp = path.with_suffix(".tmp")
    with open(tmp, "w") as f:
        json.dump(state, f)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)
    return path


def restore_state(runner, state: dict) -> dict:
    """A restart point (runner_state) made the SimRunner's running scene, its clock at the
    state's time (a resumed shift's journal runs on from it). The settle figures."""
    scene, cell, q = from_scene_state(state)
    world, settle = settled_world(runner, scene, cell, q)
    runner.install(world)
    world.data.time = max(world.data.time, float(state.get("t", 0.0)))  # sim time never runs backwards
    return settle


def build_continued(runner, tray_index: int | None = None, refill: int = 0, batch_index: int = 0):
    """A SimRunner's next scene in a shift, settled and not yet installed (the node builds and
    installs it under its lock), the hand empty: tray `tray_index` of the shift set down in
    place of the current one (its fruit leave with it), and/or `refill` fruit of batch
    `batch_index` dropped into the crate. The arm keeps its joints."""

    w = runner.world
    s = w.scene
    offset = None
    if tray_index is not None:
        offset = swap_offset(s.fruit, s.count, s.seed, tray_index) if w.cell is not None else np.zeros(3)
    batch = refill_batch(s, refill, batch_index) if refill > 0 else None
    # a refilled crate is put back by hand (field): elsewhere than it stood
    crate_offset = refill_crate_offset(s.fruit, s.count, s.seed, batch_index) if batch and w.cell else None
    scene, cell = continued_scene(
        s,
        w.cell,
        runner.ground_truth(),
        tray_offset=offset,
        batch=batch,
        batch_index=batch_index,
        crate_offset=crate_offset,
    )
    return settled_world(runner, scene, cell, w.data.qpos[w.arm_qpos_adr].copy())


def settled_world(runner, scene: SceneSpec, cell: CellDraw | None, q: np.ndarray):
    """(world, settle figures): `scene` in `cell` built with the runner's settings, the arm at q."""
    from fruitpack.sim.world import SimWorld

    world = SimWorld(
        scene,
        true_mount_offset=runner.true_mount_offset,
        ideal_depth=runner.ideal_depth,
        calibration_board=runner.calibration_board,
        cell=cell,
    )
    world.reset_robot(q)
    settle = world.settle()
    world.sleep_at_rest()
    return world, settle
