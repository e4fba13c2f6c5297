"""Grasps held by friction alone: the load at which a held fruit slips on the pads lies within
20 % of the friction cone that the pairs' coefficients and the measured pad normal forces give
(slip: more than 2 mm or 5 deg relative to the pads within 1 s), for a pull along the
approach and a twist about the contact normal."""

import mujoco
import numpy as np
import pytest

from fruitpack.evaluation.grasp_trial import FreeHandTrial
from fruitpack.robot import load_gripper_params
from fruitpack.sim.world import SimWorld
from fruitpack.workcell import crate

SLIP_MM, SLIP_DEG, HOLD_S = 2.0, 5.0, 1.0


class HeldFruit:
    """One apple picked top-down from the crate's centre by the free hand and lifted 10 cm,
    then held with gravity off, so only the applied load acts on the grip."""

    def __init__(self, noslip_iterations=None):
        world = SimWorld.build("apple", 1, 0, robot="free_hand")
        m, d = world.model, world.data
        if noslip_iterations is not None:
            m.opt.noslip_iterations = noslip_iterations
        adr = m.jnt_qposadr[m.body_jntadr[world.fruit_body_ids[0]]]
        lo, hi = crate().inner_bounds()
        d.qpos[adr : adr + 2] = (lo[:2] + hi[:2]) / 2
        world.settle()
        self.world, self.m, self.d = world, m, d
        self.trial = trial = FreeHandTrial(world)
        g = load_gripper_params()
        grasp = np.eye(4)
        grasp[:3, :3] = np.diag([1.0, -1.0, -1.0])
        grasp[:3, 3] = world.fruit_positions()[0]
        pre = grasp.copy()
        pre[:3, 3] -= grasp[:3, 2] * 0.05
        trial.gripper.move(g.max_opening, g.finger_speed_max)
        trial._set_hand(pre, teleport=True)
        mujoco.mj_forward(m, d)
        trial._step(50)
        trial._move(pre, grasp, 0.1, check_workcell=False)
        trial.gripper.grasp(0.0, 0.0, g.max_opening, trial.speed, trial.force)
        for _ in range(200):
            if not trial.gripper.busy:
                break
            trial._step(10, lambda s: grasp)
        self.lifted = grasp.copy()
        self.lifted[2, 3] += 0.10
        trial._move(grasp, self.lifted, 0.1, check_workcell=False)
        m.opt.gravity[:] = 0.0
        self.hold(0.3)
        self.fruit = world.fruit_body_ids[0]
        self.finger = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "panda_leftfinger")

    def hold(self, seconds, wrench=None):
        for _ in range(int(seconds / self.m.opt.timestep)):
            if wrench is not None:
                self.d.xfrc_applied[self.fruit] = wrench
            self.trial._step(1, lambda s: self.lifted)

    def pad_contacts(self):
        """(normal force N, sliding mu, torsional mu m) of each fruit-pad contact."""
        m, d = self.m, self.d
        out = []
        f6 = np.zeros(6)
        for k in range(d.ncon):
            c = d.contact[k]
            names = {m.geom(c.geom1).name, m.geom(c.geom2).name}
            if any(n.endswith("/pad") for n in names) and any(n.startswith("fruit0/") for n in names):
                mujoco.mj_contactForce(m, d, k, f6)
                out.append((f6[0], c.friction[0], c.friction[2]))
        return out

    def relative_pose(self):
        R = self.d.xmat[self.finger].reshape(3, 3)
        return R.T @ (self.d.xpos[self.fruit] - self.d.xpos[self.finger]), R.T @ self.d.xmat[self.fruit].reshape(3, 3)

    def slip_under(self, wrench):
        """(mm, deg) the fruit moved relative to the pads while `wrench` acted for HOLD_S."""
        p0, R0 = self.relative_pose()
        self.hold(HOLD_S, wrench)
        p1, R1 = self.relative_pose()
        angle = np.degrees(np.arccos(np.clip((np.trace(R1 @ R0.T) - 1) / 2, -1, 1)))
        return 1000 * np.linalg.norm(p1 - p0), angle


def _load(held, mode, fraction):
    contacts = held.pad_contacts()
    assert len(contacts) >= 2, "the fruit must touch both pads"
    if mode == "pull":  # along the approach: both pads' sliding friction
        cone = sum(n * mu for n, mu, _ in contacts)
        return np.concatenate([fraction * cone * held.lifted[:3, 2], np.zeros(3)]), contacts
    # about the contact normal (the fingers' closing axis): both pads' torsional friction
    cone = sum(n * mu_t for n, _, mu_t in contacts)
    axis = held.d.xmat[held.finger].reshape(3, 3)[:, 1]
    return np.concatenate([np.zeros(3), fraction * cone * axis]), contacts


def _slipped(mm_deg):
    return mm_deg[0] > SLIP_MM or mm_deg[1] > SLIP_DEG


@pytest.mark.parametrize("mode", ["pull", "twist"])
def test_the_grip_slips_at_its_friction_cone_within_20_percent(mode):
    held = HeldFruit()
    wrench, contacts = _load(held, mode, 0.8)
    below = held.slip_under(wrench)
    assert not _slipped(below), f"{mode} at 80 % of the cone slipped {below[0]:.2f} mm, {below[1]:.2f} deg"
    held = HeldFruit()
    wrench, _ = _load(held, mode, 1.2)
    above = held.slip_under(wrench)
    assert _slipped(above), f"{mode} at 120 % of the cone held ({above[0]:.2f} mm, {above[1]:.2f} deg)"


def test_each_pad_presses_with_the_commanded_grasp_force():
    held = HeldFruit()
    normals = [n for n, _, _ in held.pad_contacts()]
    force = held.trial.force
    # One contact per pad on the apple's ellipsoid; each within 10 % of the grasp force.
    assert len(normals) == 2
    assert all(abs(n - force) < 0.1 * force for n in normals), normals


def test_without_noslip_the_soft_contacts_creep_below_the_cone():
    """Why the model keeps noslip_iterations: without them a pull at 80 % of the cone slips."""
    held = HeldFruit(noslip_iterations=0)
    wrench, _ = _load(held, "pull", 0.8)
    assert _slipped(held.slip_under(wrench))
