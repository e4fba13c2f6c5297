"""A grasp tried in MuJoCo with the free-floating hand (SimWorld(robot="free_hand")), the VGN
protocol: the hand appears at the pre-grasp (PRE_GRASP back along the approach) with the
fingers open, moves along the approach to the grasp, closes with the grasp force, lifts LIFT
straight up and holds HOLD. Success: the target fruit is held (risen at least LIFT / 2 and
touching both fingers) at the end."""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from fruitpack.robot import load_gripper_params
from fruitpack.robot.transforms import mat_to_quat
from fruitpack.sim.driver import GripperModel

PRE_GRASP = 0.05  # m
LIFT = 0.10  # m
HOLD = 1.0  # s
APPROACH_SPEED = 0.1  # m/s
LIFT_SPEED = 0.1  # m/s
CLOSE_TIMEOUT = 2.0  # s


@dataclass
class TrialResult:
    success: bool
    reason: str
    lifted_mm: float = 0.0
    grasp_width: float = 0.0


class FreeHandTrial:
    def __init__(self, world, grasp_force: float | None = None, grasp_speed: float | None = None):
        from fruitpack.config import grip_for

        if world.robot_kind != "free_hand":
            raise ValueError("grasp trials need SimWorld(..., robot='free_hand')")
        self.world, self.model, self.data = world, world.model, world.data
        g = load_gripper_params()
        self.tcp_z = g.tcp_z
        force, speed = grip_for(world.scene.fruit)
        self.force = force if grasp_force is None else grasp_force
        self.speed = speed if grasp_speed is None else grasp_speed
        self.gripper = GripperModel(self.model, self.data, g.max_opening, g.finger_speed_max, g.finger_force_max)
        hand = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_BODY, "panda_hand")
        target = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_BODY, "hand_target")
        self.mocap = int(self.model.body_mocapid[target])
        free = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_JOINT, "hand_free")
        self.free_qpos = int(self.model.jnt_qposadr[free])
        self.free_dof = int(self.model.jnt_dofadr[free])
        hand_bodies = {hand} | {
            mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_BODY, n)
            for n in ("panda_hand_tcp", "panda_leftfinger", "panda_rightfinger")
        }
        self.hand_geoms = np.isin(self.model.geom_bodyid, list(hand_bodies))
        self.finger_bodies = [
            mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_BODY, n)
            for n in ("panda_leftfinger", "panda_rightfinger")
        ]
        self.fruit_geoms = world._geom_to_fruit >= 0

    # ----------------------------------------------------------------- helpers
    def _set_hand(self, T_world_tcp: np.ndarray, teleport: bool = False):
        """Move the weld's target to put the TCP at T_world_tcp; `teleport` puts the hand
        itself there at rest too (the start of a trial)."""
        pos = T_world_tcp[:3, 3] - T_world_tcp[:3, 2] * self.tcp_z
        quat = mat_to_quat(T_world_tcp[:3, :3])
        self.data.mocap_pos[self.mocap] = pos
        self.data.mocap_quat[self.mocap] = quat
        if teleport:
            self.data.qpos[self.free_qpos : self.free_qpos + 3] = pos
            self.data.qpos[self.free_qpos + 3 : self.free_qpos + 7] = quat
            self.data.qvel[self.free_dof : self.free_dof + 6] = 0.0

    def _hand_hits_workcell(self) -> bool:
        for k in range(self.data.ncon):
            c = self.data.contact[k]
            g1, g2 = c.geom1, c.geom2
            for a, b in ((g1, g2), (g2, g1)):
                if self.hand_geoms[a] and not self.hand_geoms[b] and not self.fruit_geoms[b]:
                    return True
        return False

    def _touching(self, fruit: int) -> set:
        touched = set()
        for k in range(self.data.ncon):
            c = self.data.contact[k]
            for a, b in ((c.geom1, c.geom2), (c.geom2, c.geom1)):
                if self.world._geom_to_fruit[a] == fruit and int(self.model.geom_bodyid[b]) in self.finger_bodies:
                    touched.add(int(self.model.geom_bodyid[b]))
        return touched

    def _step(self, n: int, path=None):
        dt = self.model.opt.timestep
        for i in range(n):
            if path is not None:
                self._set_hand(path((i + 1) / n))
            self.gripper.update(dt)
            mujoco.mj_step(self.model, self.data)

    def _move(self, start: np.ndarray, goal: np.ndarray, speed: float, check_workcell: bool) -> bool:
        distance = np.linalg.norm(goal[:3, 3] - start[:3, 3])
        steps = max(int(distance / speed / self.model.opt.timestep), 1)
        chunk = 20
        for k in range(0, steps, chunk):
            n = min(chunk, steps - k)

            def path(s, k=k, n=n):
                T = start.copy()
                T[:3, 3] = start[:3, 3] + (goal[:3, 3] - start[:3, 3]) * (k + s * n) / steps
                return T

            self._step(n, path)
            if check_workcell and self._hand_hits_workcell():
                return False
        return True

    # ----------------------------------------------------------------- the trial
    def run(self, T_world_tcp: np.ndarray, width: float, target: int) -> TrialResult:
        g = load_gripper_params()
        width = float(np.clip(width, 0.0, g.max_opening))
        start_z = float(self.world.fruit_positions()[target, 2])
        pre = T_world_tcp.copy()
        pre[:3, 3] -= T_world_tcp[:3, 2] * PRE_GRASP
        # Fingers opened to the grasp's width at the pre-grasp, before the hand moves in.
        for j in ("panda_finger_joint1", "panda_finger_joint2"):
            jid = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_JOINT, j)
            self.data.qpos[self.model.jnt_qposadr[jid]] = width / 2
            self.data.qvel[self.model.jnt_dofadr[jid]] = 0.0
        self.gripper.move(width, g.finger_speed_max)
        self._set_hand(pre, teleport=True)
        mujoco.mj_forward(self.model, self.data)
        if self._hand_hits_workcell():
            return TrialResult(False, "the hand collides with the workcell at the pre-grasp")
        self._step(50)
        if not self._move(pre, T_world_tcp, APPROACH_SPEED, check_workcell=True):
            return TrialResult(False, "the hand hit the workcell on the approach")
        self.gripper.grasp(0.0, 0.0, g.max_opening, self.speed, self.force)
        t = 0.0
        while self.gripper.busy and t < CLOSE_TIMEOUT:
            self._step(10, lambda s: T_world_tcp)
            t += 10 * self.model.opt.timestep
        closed_width = self.gripper.width()
        if closed_width < 0.004:
            return TrialResult(False, "nothing between the fingers", grasp_width=closed_width)
        lifted = T_world_tcp.copy()
        lifted[2, 3] += LIFT
        self._move(T_world_tcp, lifted, LIFT_SPEED, check_workcell=False)
        self._step(int(HOLD / self.model.opt.timestep), lambda s: lifted)
        rise = float(self.world.fruit_positions()[target, 2]) - start_z
        held = len(self._touching(target)) == 2 and rise > LIFT / 2
        reason = "held" if held else ("the target slipped out" if rise <= LIFT / 2 else "not held by both fingers")
        return TrialResult(held, reason, 1000 * rise, closed_width)
