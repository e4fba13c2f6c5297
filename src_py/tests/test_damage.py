"""Damage that means something (fruitpack.sim.damage): a fruit the hand places into a tray
cell has impacts but no bruise event, the same fruit let go from above its kind's bruising
drop height has one, and the grip force recorded is the commanded grasp force."""

import mujoco
import numpy as np
import pytest

from fruitpack.evaluation.grasp_trial import FreeHandTrial
from fruitpack.loop.settings import LoopSettings
from fruitpack.robot import load_gripper_params
from fruitpack.sim.damage import DamageRecorder, bruise_energy
from fruitpack.sim.world import SimWorld
from fruitpack.workcell import crate, load_fruit_catalogue, tray


class CarriedApple:
    """One apple picked top-down at its centre from the middle of the crate by the free hand,
    with a DamageRecorder stepped alongside."""

    def __init__(self):
        world = SimWorld.build("apple", 1, 0, robot="free_hand")
        m, d = world.model, world.data
        adr = m.jnt_qposadr[m.body_jntadr[world.fruit_body_ids[0]]]
        lo, hi = crate().inner_bounds()
        d.qpos[adr : adr + 2] = (lo[:2] + hi[:2]) / 2
        world.settle()
        self.world, self.m, self.d = world, m, d
        f = world.scene.fruits[0]
        self.recorder = DamageRecorder(m, world._geom_to_fruit, world.fruit_body_ids, [f.kind], [f.mass])
        self.trial = FreeHandTrial(world)
        g = load_gripper_params()
        self.pose = np.eye(4)
        self.pose[:3, :3] = np.diag([1.0, -1.0, -1.0])
        self.pose[:3, 3] = world.fruit_positions()[0]
        above = self.pose.copy()
        above[2, 3] += 0.05
        self.trial.gripper.move(g.max_opening, g.finger_speed_max)
        self.trial._set_hand(above, teleport=True)
        mujoco.mj_forward(m, d)
        self.step(0.05)
        self.move_to(self.pose)
        self.trial.gripper.grasp(0.0, 0.0, g.max_opening, self.trial.speed, self.trial.force)
        while self.trial.gripper.busy:
            self.step(0.01)
        self.step(0.2)

    def step(self, seconds):
        for _ in range(int(round(seconds / self.m.opt.timestep))):
            self.trial._step(1, lambda s: self.pose)
            self.recorder.update(self.d)

    def move_to(self, goal, speed=0.1):
        start = self.pose.copy()
        n = max(int(np.linalg.norm(goal[:3, 3] - start[:3, 3]) / speed / self.m.opt.timestep), 1)
        for k in range(n):
            self.pose = start.copy()
            self.pose[:3, 3] = start[:3, 3] + (goal[:3, 3] - start[:3, 3]) * (k + 1) / n
            self.step(self.m.opt.timestep)
        self.pose = goal.copy()

    def fruit_depth_below_tcp(self):
        """How far the apple's lowest point is below the TCP (its ellipsoid's extent along z)."""
        f = self.world.scene.fruits[0]
        R = self.d.xmat[self.world.fruit_body_ids[0]].reshape(3, 3)
        extent = np.sqrt(np.sum((R[2, :] * np.asarray(f.size)) ** 2))
        centre = self.d.xpos[self.world.fruit_body_ids[0], 2]
        return self.pose[2, 3] - (centre - extent)

    def let_go_over_cell(self, tcp_height):
        """Carry the apple over a tray cell, the TCP `tcp_height` above the plate, and open."""
        t = tray()
        cell = t.cell_center_world(*t.fruit_cells()[0])
        lift = self.pose.copy()
        lift[2, 3] = crate().floor_z + crate().inner_size[2] + 0.15
        self.move_to(lift, 0.2)
        over = lift.copy()
        over[:2, 3] = cell[:2]
        self.move_to(over, 0.2)
        release = over.copy()
        release[2, 3] = cell[2] + tcp_height
        self.move_to(release, 0.1)
        self.step(0.3)
        g = load_gripper_params()
        self.trial.gripper.move(g.max_opening, g.finger_speed_max)
        self.step(1.5)
        return self.recorder.snapshot()[0]


def test_a_placed_apple_has_no_bruise_event():
    """Let go where the picking loop lets go (LoopSettings.release_height of the grip's width)."""
    apple = CarriedApple()
    height = LoopSettings.from_config({"fruit": "apple"}).release_height(apple.trial.gripper.width())
    damage = apple.let_go_over_cell(height)
    assert damage.left_crate and damage.impacts, "the apple lands in its cell: at least one impact"
    energy = max(i.energy for i in damage.impacts)
    assert damage.bruise_events == 0, (
        f"largest impact {energy * 1000:.1f} mJ, threshold {damage.bruise_energy * 1000:.1f} mJ"
    )
    assert energy < 0.5 * damage.bruise_energy


def test_an_apple_dropped_from_its_bruising_height_has_a_bruise_event():
    apple = CarriedApple()
    height = float(load_fruit_catalogue()["apple"]["bruise"]["drop_height_m"])
    damage = apple.let_go_over_cell(apple.fruit_depth_below_tcp() + 1.2 * height)
    hits = [i for i in damage.impacts if i.other == "tray"]
    assert hits and damage.bruise_events >= 1
    first = hits[0]
    # The speed measured is the free fall's sqrt(2 g h) within 10 % (the fingers let go gently).
    assert first.speed == pytest.approx(np.sqrt(2 * 9.81 * 1.2 * height), rel=0.1)
    assert damage.bruise_energy == pytest.approx(bruise_energy("apple", apple.world.scene.fruits[0].mass))


def test_the_grip_force_recorded_is_the_commanded_force():
    apple = CarriedApple()
    lift = apple.pose.copy()
    lift[2, 3] += 0.1
    apple.move_to(lift)
    apple.step(0.5)
    grip = apple.recorder.snapshot()[0].max_grip_force
    assert grip == pytest.approx(apple.trial.force, rel=0.1)
