"""SimRunner: the simulation as the sim node drives it, ROS-free.

One `step(arm_command_time)` advances MuJoCo by 1 ms with the driver models applied; the
node publishes what `joint_state()`, `render()` and `ground_truth()` return and feeds
commands and gripper actions in. Fault hooks stand in for the failures every later issue
tests against (SPEC "fault hooks")."""

from __future__ import annotations

from dataclasses import replace

import mujoco
import numpy as np

from fruitpack.robot.params import load_gripper_params, load_robot_params
from fruitpack.sim.camera import Frame
from fruitpack.sim.contacts import (
    arm_workcell_contact,
    contact_groups,
    held_fruit,
    robot_geom_mask,
    strongest_robot_contacts,
)
from fruitpack.sim.damage import DamageRecorder
from fruitpack.sim.driver import ArmDriver, GripperModel
from fruitpack.sim.franka_safety import CollisionReflex, CollisionThresholds, SafetyState, torque_limited_command
from fruitpack.sim.realism import check_realism
from fruitpack.sim.runner_records import FAULTS, MOVING_JOINT_SPEED, FruitTruth, JointStateSample, RunnerStats
from fruitpack.sim.truth import fruit_truth
from fruitpack.sim.world import SimWorld
from fruitpack.workcell import tray


class SimRunner:
    def __init__(
        self,
        fruit: str = "apple",
        count: int = 15,
        seed: int = 0,
        command_timeout: float = 0.02,
        ideal_depth: bool = False,
        true_mount_offset: np.ndarray | None = None,
        layout: str = "random",
        calibration_board: bool = False,
        collision_reflex: bool | None = None,
        realism: str = "nominal",
    ):
        """realism: the scenes' profile (sim.realism), `field` draws each scene's true cell;
        collision_reflex: the Panda's reflex at franka_control's collision thresholds (False:
        the arm pushes on up to its torque limits); None: as the profile has it, on in `field`
        (a Panda under franka_control), off in `nominal` (the world as it was before the reflex)."""
        self.robot = load_robot_params()
        self.realism = check_realism(realism)
        self.collision_reflex = (realism == "field") if collision_reflex is None else bool(collision_reflex)
        self.thresholds = CollisionThresholds.from_config()
        self.gripper_params = load_gripper_params()
        self.command_timeout = command_timeout
        self.ideal_depth = ideal_depth
        self.true_mount_offset = true_mount_offset
        self.layout = layout  # scene layout (sim.scene.LAYOUTS) of every scene built
        self.calibration_board = calibration_board  # the hand-eye calibration board on the table
        self.stats = RunnerStats()
        self._arm_commanded = False
        self.reset(fruit, count, seed)

    # ----------------------------------------------------------------- scene
    def reset(self, fruit: str, count: int, seed: int) -> dict:
        """Build, settle and install a new scene."""
        world, settle = self.build_scene(fruit, count, seed)
        self.install(world)
        return settle

    def build_scene(self, fruit: str, count: int, seed: int):
        """A new settled world, not yet installed (slow: the node does this outside its lock)."""
        world = SimWorld.build(
            fruit,
            count,
            seed,
            layout=self.layout,
            realism=self.realism,
            ideal_depth=self.ideal_depth,
            true_mount_offset=self.true_mount_offset,
            calibration_board=self.calibration_board,
        )
        settle = world.settle()
        world.sleep_at_rest()
        return world, settle

    def continue_scene(self, tray_index: int | None = None, refill: int = 0, batch_index: int = 0) -> dict:
        """A shift's change of scene (sim.continuation.build_continued), installed."""
        from fruitpack.sim.continuation import build_continued

        world, settle = build_continued(self, tray_index, refill, batch_index)
        self.install(world)
        return settle

    def install(self, world: SimWorld):
        """Make `world` the running scene, with fresh driver and gripper models."""
        old = getattr(self, "world", None)
        # Sim time never runs backwards (ROS nodes on /clock treat that as an error): a new
        # scene starts at the old scene's time.
        world.data.time = 0.0 if old is None else old.data.time
        if old is not None:
            old.close()
        self.world = world
        self.driver = ArmDriver(self.robot.velocity_max, self.command_timeout)
        g = self.gripper_params
        self.gripper = GripperModel(world.model, world.data, g.max_opening, g.finger_speed_max, g.finger_force_max)
        self.damage = DamageRecorder(
            world.model,
            world._geom_to_fruit,
            world.fruit_body_ids,
            [f.kind for f in world.scene.fruits],
            [f.mass for f in world.scene.fruits],
            world.crate_transform,
        )
        # The field profile's joint encoders: an offset per scene and noise per sample.
        cell = world.cell
        self._encoder_offset = np.zeros(self.driver.dof) if cell is None else cell.encoder_offset[: self.driver.dof]
        self._encoder_noise = 0.0 if cell is None else cell.encoder_noise
        self._encoder_rng = np.random.default_rng([world.scene.seed, 0x656E63])
        self._arm_geoms, self._workcell_geoms = contact_groups(world)
        self._robot_geoms = robot_geom_mask(world)
        self.reflex = CollisionReflex(self.thresholds, self.dt)
        self._tcp_site = mujoco.mj_name2id(world.model, mujoco.mjtObj.mjOBJ_SITE, "tcp")
        self._jac = (np.zeros((3, world.model.nv)), np.zeros((3, world.model.nv)))
        self._qfrc_contact = np.zeros(world.model.nv)
        self._servo_kv = world.model.actuator_gainprm[: self.driver.dof, 0].copy()  # velocity servos: gain = kv
        self._gravity_load = np.zeros(self.driver.dof)  # the gravity torques the motors held in the last step
        self._friction_backup = None
        self._marker_backup = None
        for f in FAULTS:
            self.stats.faults[f] = False
        self._frozen_frame: Frame | None = None
        s = world.scene
        self.scene_id = (s.fruit, s.count, s.seed)

    @property
    def time(self) -> float:
        return float(self.world.data.time)

    @property
    def dt(self) -> float:
        return float(self.world.model.opt.timestep)

    # ----------------------------------------------------------------- stepping
    @property
    def moving(self) -> bool:
        """The arm was commanded to move in the last step, or a gripper action is running."""
        return self._arm_commanded or self.gripper.busy

    def step(self):
        w = self.world
        # In REFLEX the arm is stopped and held (zero velocity) until error recovery.
        v = np.zeros(self.driver.dof) if self.reflex.in_reflex else self.driver.velocity(self.time)
        self._arm_commanded = bool(np.any(np.abs(v) > MOVING_JOINT_SPEED))
        if self.driver.dof:
            d = w.data
            self._gravity_load = d.qfrc_gravcomp[w.arm_dof_adr].copy()
            w.data.ctrl[: self.driver.dof] = torque_limited_command(
                v, d.qvel[w.arm_dof_adr], self._gravity_load, self._servo_kv, self.robot.effort_max
            )
        self.gripper.update(self.dt)
        if self.stats.faults["slip_held_fruit"]:
            self._make_held_fruit_slip()
        mujoco.mj_step(w.model, w.data)
        self._update_safety()
        self.damage.update(w.data)
        self._record_arm_contacts()
        self.stats.steps += 1

    def command(self, values) -> str | None:
        if self.reflex.in_reflex:
            reason = self.driver.validate(values)
            if reason is not None:
                self.stats.rejected_commands += 1
                return reason
            self.stats.refused_in_reflex += 1
            return f"robot in REFLEX ({self.reflex.cause}): motion refused until error recovery"
        reason = self.driver.command(values, self.time)
        if reason is not None:
            self.stats.rejected_commands += 1
        return reason

    # ----------------------------------------------------------------- the Panda's safety
    def external_forces(self):
        """(tau_ext (7,), wrench at the TCP (6,), world axes) that contacts put on the arm this
        step: the contact forces mapped through the contact Jacobians onto the arm's joints (the
        held fruit's weight included, as the robot's estimate includes an unset load), and the
        wrench at the TCP that explains them (the robot's K_F_ext_hat_K: pinv(J^T) tau_ext)."""
        w = self.world
        m, d = w.model, w.data
        tau = np.zeros(self.driver.dof)
        wrench = np.zeros(6)
        n = d.ncon
        if n == 0 or not self.driver.dof:
            return tau, wrench
        g = d.contact.geom[:n]
        if not (self._robot_geoms[g[:, 0]] | self._robot_geoms[g[:, 1]]).any():
            return tau, wrench
        contact_rows = d.efc_type[: d.nefc] >= int(mujoco.mjtConstraint.mjCNSTR_CONTACT_FRICTIONLESS)
        force = np.where(contact_rows, d.efc_force[: d.nefc], 0.0)
        mujoco.mj_mulJacTVec(m, d, self._qfrc_contact, force)
        tau = self._qfrc_contact[w.arm_dof_adr].copy()
        jacp, jacr = self._jac
        mujoco.mj_jacSite(m, d, jacp, jacr, self._tcp_site)
        J = np.vstack([jacp[:, w.arm_dof_adr], jacr[:, w.arm_dof_adr]])
        wrench = np.linalg.lstsq(J.T, tau, rcond=1e-6)[0]
        return tau, wrench

    def tcp_rotation(self) -> np.ndarray:
        """The TCP frame's axes in the world (3x3): where F_ext (the hand's frame) is expressed."""
        return self.world.data.site_xmat[self._tcp_site].reshape(3, 3).copy()

    def _update_safety(self):
        # Only an armed reflex needs the estimate every step (its filter, its trip); with the
        # reflex off, safety_state() computes it when asked, off the 1 kHz step.
        if not self.collision_reflex:
            return
        tau, wrench = self.external_forces()
        if self.reflex.update(tau, wrench) is not None:
            self.driver.reset()  # the running command is dropped: motion resumes only on new ones
            # The sim knows what the robot hit (a real Panda does not): named in the cause, so a
            # reflex in a benchmark log says whether a finger met the crate, a fruit or the tray.
            touched = strongest_robot_contacts(self.world, self._robot_geoms, self._tcp_site)
            if touched:
                self.reflex.cause += f" (sim: {touched})"

    def safety_state(self) -> SafetyState:
        if not self.collision_reflex:
            self.reflex.observe(*self.external_forces())
        return self.reflex.state()

    def error_recovery(self) -> str | None:
        """franka_control's error_recovery: leaves REFLEX (always succeeds, as on the robot; a
        contact still pressing trips the reflex again at the next step)."""
        self.reflex.recover()
        self.driver.reset()
        return None

    def set_joint_positions(self, q) -> str | None:
        """Put the arm at rest at q (simulation set-up; commands are cleared)."""
        q = np.asarray(q, dtype=float)
        if q.shape != (self.driver.dof,) or not np.all(np.isfinite(q)):
            return f"expected {self.driver.dof} finite joint positions"
        if np.any(q < self.robot.position_min) or np.any(q > self.robot.position_max):
            return "joint positions outside the limits"
        self.driver.reset()
        self.world.reset_robot(q, opening=self.gripper.width())
        return None

    def joint_state(self) -> JointStateSample:
        w = self.world
        q = w.data.qpos[w.arm_qpos_adr] + self._encoder_offset
        if self._encoder_noise > 0:
            q = q + self._encoder_rng.normal(scale=self._encoder_noise, size=q.shape)
        v = w.data.qvel[w.arm_dof_adr]
        # tau_J: the joint's whole motor torque, servo and gravity load (within the effort limits).
        tau = w.data.actuator_force[: self.driver.dof] + self._gravity_load
        fingers = self.gripper.finger_positions()
        names = list(self.robot.joint_names) + ["panda_finger_joint1", "panda_finger_joint2"]
        return JointStateSample(
            self.time,
            names,
            np.concatenate([q, fingers]),
            np.concatenate([v, [0.0, 0.0]]),
            np.concatenate([tau, [0.0, 0.0]]),
        )

    def set_fault(self, name: str, enabled: bool) -> str | None:
        if name not in FAULTS:
            return f"unknown fault '{name}'; known: {', '.join(FAULTS)}"
        self.stats.faults[name] = enabled
        if name == "freeze_camera" and not enabled:
            self._frozen_frame = None
        if name == "hide_tray_marker":
            self._cover_marker(enabled)
        if name == "knock_placed_fruit_off" and enabled:
            self._knock_placed_fruit_off()
        if name == "slip_held_fruit" and not enabled and self._friction_backup is not None:
            self.world.model.pair_friction[:] = self._friction_backup
            self._friction_backup = None
        return None

    def _cover_marker(self, covered: bool):
        model = self.world.model
        ids = sorted(m for _, _, m in tray().marker_cells)
        gid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, f"tray/marker{ids[0]}")
        if covered and self._marker_backup is None:
            self._marker_backup = (int(model.geom_matid[gid]), model.geom_rgba[gid].copy())
            model.geom_matid[gid] = -1
            model.geom_rgba[gid] = [0.95, 0.95, 0.95, 1.0]
        elif not covered and self._marker_backup is not None:
            model.geom_matid[gid], model.geom_rgba[gid] = self._marker_backup
            self._marker_backup = None

    # ----------------------------------------------------------------- camera
    def snapshot(self) -> mujoco.MjData:
        """A copy of the sim state to render from while stepping goes on."""
        snap = mujoco.MjData(self.world.model)
        mujoco.mj_copyData(snap, self.world.model, self.world.data)
        return snap

    def render(self, renderer=None, data: mujoco.MjData | None = None, with_instances: bool = True) -> Frame:
        """The wrist camera's frame, with the camera faults applied."""
        # Rendered even while frozen: the camera's frame rate (and the sim's speed) stay as they are.
        if renderer is None:
            frame = self.world.render("wrist", with_instances=with_instances)
        else:
            frame = renderer.render(self.world.data if data is None else data, "wrist", with_instances=with_instances)
        if self.stats.faults["freeze_camera"]:
            if self._frozen_frame is None:
                self._frozen_frame = frame  # the scene as it was: the depth faults still apply on top
            frame = self._frozen_frame
        if self.stats.faults["nan_depth"] or self.stats.faults["zero_depth"]:
            frame = replace(frame, depth=np.full_like(frame.depth, np.nan if self.stats.faults["nan_depth"] else 0.0))
        return frame

    def _knock_placed_fruit_off(self):
        """Each fruit dropped into the crate that lies on the tray now, set down on the table beyond
        the tray's +x edge, at rest, 9 cm apart (the fruit the scene put on the tray stay)."""
        w = self.world
        t = tray() if w.cell is None else w.cell.true_tray()
        beyond = t.pose() @ np.array([t.size_xy[0] / 2 + 0.08, 0.0, 0.0, 1.0])
        from fruitpack.sim.continuation import dropped_in_crate

        knocked = 0
        for k, f in enumerate(self.ground_truth()):
            if f.location != "tray" or not dropped_in_crate(w.scene.fruits[k], w.cell):
                continue
            jnt = w.model.body_jntadr[w.fruit_body_ids[k]]
            adr, dof = w.model.jnt_qposadr[jnt], w.model.jnt_dofadr[jnt]
            y = beyond[1] + 0.09 * knocked
            w.data.qpos[adr : adr + 3] = [beyond[0], y, w.scene.fruits[k].half_extent[2] + 0.002]
            w.data.qvel[dof : dof + 6] = 0.0
            knocked += 1
        mujoco.mj_forward(w.model, w.data)

    # ----------------------------------------------------------------- ground truth
    def _make_held_fruit_slip(self):
        """The held fruit's skin turns slippery on the pads (its explicit fruit-pad pairs)."""
        w = self.world
        held = held_fruit(self.world)
        if not held:
            return
        if self._friction_backup is None:
            self._friction_backup = w.model.pair_friction.copy()
        fruit_pairs = np.isin(w._geom_to_fruit[w.model.pair_geom1], held) | np.isin(
            w._geom_to_fruit[w.model.pair_geom2], held
        )
        # Sliding and torsional friction scaled down to a sliding coefficient of 0.02 (again each
        # step while held: from then on the factor is 1).
        pf = w.model.pair_friction
        pf[fruit_pairs, :3] *= 0.02 / np.maximum(pf[fruit_pairs, :1], 1e-9)

    def _record_arm_contacts(self):
        touched = arm_workcell_contact(self.world, self._arm_geoms, self._workcell_geoms)
        if touched:
            self.stats.arm_contact_steps += 1
            self.stats.last_arm_contact = touched

    def ground_truth(self) -> list[FruitTruth]:
        return fruit_truth(self.world, held_fruit(self.world), self.damage.snapshot())

    def close(self):
        self.world.close()
