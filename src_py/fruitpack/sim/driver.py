"""The robot-side models of the simulation, behind the same interface as the hardware:

- ArmDriver: the joint-velocity command interface (as a JointGroupVelocityController under
  franka_control): commands are validated (size, finite, within the velocity limits), and a
  command older than `command_timeout` is replaced by zero (the command-timeout velocity
  controller fruitpack asks for on hardware); `command_timeout = 0` keeps the last command
  forever, as a plain JointGroupVelocityController does (the hazard the hardware issue
  documents).
- GripperModel: franka_gripper's move, grasp, homing and stop on the MuJoCo fingers, with
  the grasp's force limit and epsilon test, reporting the finger width.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import mujoco
import numpy as np


class ArmDriver:
    def __init__(self, velocity_limits: Sequence[float], command_timeout: float = 0.02):
        self.velocity_limits = np.asarray(velocity_limits, dtype=float)
        self.command_timeout = float(command_timeout)
        self._command = np.zeros(len(self.velocity_limits))
        self._stamp: float | None = None
        self.rejected = 0

    @property
    def dof(self) -> int:
        return len(self.velocity_limits)

    def validate(self, values) -> str | None:
        """None if the command is acceptable, else the reason it is rejected."""
        try:
            v = np.asarray(values, dtype=float)
        except (TypeError, ValueError):
            return "command is not a list of numbers"
        if v.shape != (self.dof,):
            return f"command has {v.size} values, expected {self.dof}"
        if not np.all(np.isfinite(v)):
            return "command contains a non-finite value"
        over = np.abs(v) > self.velocity_limits * (1 + 1e-9)
        if np.any(over):
            j = int(np.argmax(over))
            return f"joint {j + 1} velocity {v[j]:.3f} rad/s exceeds its limit {self.velocity_limits[j]:.3f}"
        return None

    def command(self, values, now: float) -> str | None:
        """Take a command at sim time `now`. A rejected command changes nothing (the previous
        command keeps ageing towards its timeout); returns the reason or None."""
        reason = self.validate(values)
        if reason is not None:
            self.rejected += 1
            return reason
        self._command = np.asarray(values, dtype=float).copy()
        self._stamp = now
        return None

    @property
    def last_command_time(self) -> float | None:
        return self._stamp

    def velocity(self, now: float) -> np.ndarray:
        """The velocity the joints are driven at, at sim time `now`."""
        if self._stamp is None:
            return np.zeros(self.dof)
        if self.command_timeout > 0 and now - self._stamp > self.command_timeout:
            return np.zeros(self.dof)
        return self._command.copy()

    def reset(self):
        self._command[:] = 0.0
        self._stamp = None


@dataclass
class GripperResult:
    success: bool
    error: str = ""
    generation: int = 0  # which action this is the result of


class GripperModel:
    """franka_gripper on the simulated fingers. Widths are finger-to-finger (m); a position
    servo drives the half-opening and a force motor holds a grasp. Actions are started with
    move/grasp/homing/stop and advanced by update() every sim step; `done` carries the result
    when one finishes, tagged with the action's `generation` (a new action supersedes the
    running one).

    Forces: the servo acts on finger 1 and finger 2 follows through an equality constraint,
    so in equilibrium each pad presses with half the actuator force; the actuator therefore
    gets twice the requested grasp force, and each pad presses the object with that force."""

    STALL_SPEED = 0.002  # m/s: fingers slower than this for STALL_TIME have stopped
    STALL_TIME = 0.05
    MOVE_TOLERANCE = 0.001  # franka_gripper's default move tolerance

    def __init__(
        self, model: mujoco.MjModel, data: mujoco.MjData, max_width: float, max_speed: float, max_force: float
    ):
        self.model, self.data = model, data
        self.max_width, self.max_speed, self.max_force = max_width, max_speed, max_force
        self.actuator = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, "gripper")
        self.force_actuator = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, "gripper_force")
        self.generation = 0
        self._holding_force = 0.0
        j1 = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, "panda_finger_joint1")
        j2 = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, "panda_finger_joint2")
        self._qadr = [model.jnt_qposadr[j1], model.jnt_qposadr[j2]]
        self._vadr = [model.jnt_dofadr[j1], model.jnt_dofadr[j2]]
        self._action: str | None = None
        self._target = self.width()
        self._goal_width = 0.0
        self._speed = max_speed
        self._eps = (0.005, 0.005)
        self._stalled_for = 0.0
        self.done: GripperResult | None = None
        self.grasped = False
        self._set_force(max_force)

    # --------------------------------------------------------------- state
    def width(self) -> float:
        return float(self.data.qpos[self._qadr[0]] + self.data.qpos[self._qadr[1]])

    def finger_positions(self):
        return [float(self.data.qpos[a]) for a in self._qadr]

    def speed(self) -> float:
        return float(abs(self.data.qvel[self._vadr[0]]) + abs(self.data.qvel[self._vadr[1]]))

    @property
    def busy(self) -> bool:
        return self._action is not None

    def _set_force(self, force: float):
        """Position servo limited so that each pad pushes with at most `force`."""
        self.model.actuator_forcerange[self.actuator] = [-2.0 * force, 2.0 * force]
        self._holding_force = 0.0

    def _hold(self, force: float):
        """Servo off, force motor closing so that each pad presses with `force`."""
        self.model.actuator_forcerange[self.actuator] = [0.0, 0.0]
        self._holding_force = force

    def _start(self, action: str, goal_width: float, speed: float):
        self.generation += 1
        self.done = None
        self._action = action
        self._goal_width = goal_width
        self._speed = min(max(speed, 1e-4), self.max_speed)
        self._target = self.width()
        self._stalled_for = 0.0

    # --------------------------------------------------------------- actions
    def move(self, width: float, speed: float) -> str | None:
        if not (math.isfinite(width) and math.isfinite(speed)):
            return "width and speed must be finite"
        if not 0.0 <= width <= self.max_width:
            return f"width {width:.4f} m outside [0, {self.max_width}]"
        if speed <= 0:
            return "speed must be positive"
        self.grasped = False
        self._set_force(self.max_force)
        self._start("move", width, speed)
        return None

    def grasp(self, width: float, eps_inner: float, eps_outer: float, speed: float, force: float) -> str | None:
        values = (width, eps_inner, eps_outer, speed, force)
        if not all(math.isfinite(v) for v in values):
            return "grasp parameters must be finite"
        if not 0.0 <= width <= self.max_width:
            return f"width {width:.4f} m outside [0, {self.max_width}]"
        if eps_inner < 0 or eps_outer < 0 or speed <= 0:
            return "epsilons must be non-negative and speed positive"
        if not 0.0 < force <= self.max_force:
            return f"force {force:.1f} N outside (0, {self.max_force}]"
        self._eps = (eps_inner, eps_outer)
        self._set_force(force)
        self._start("grasp", 0.0, speed)  # close until the object stops the fingers
        self._grasp_width = width
        self._grasp_force = force
        return None

    def homing(self) -> str | None:
        self.grasped = False
        self._set_force(self.max_force)
        self._start("homing", self.max_width, self.max_speed)
        return None

    def stop(self) -> str | None:
        if self._action is not None:
            self._finish(False, "stopped")
        self._target = self.width()
        self._set_force(self.max_force)
        self.grasped = False
        return None

    def _finish(self, success: bool, error: str = ""):
        self._action = None
        self.done = GripperResult(success, error, self.generation)

    # --------------------------------------------------------------- stepping
    def update(self, dt: float):
        """Advance the running action by one step: ramp the target at the requested speed and
        detect the end (target reached, or fingers stalled on an object)."""
        if self._action is not None:
            step = self._speed * dt
            self._target += float(np.clip(self._goal_width - self._target, -step, step))
            stalled = self.speed() < self.STALL_SPEED
            self._stalled_for = self._stalled_for + dt if stalled else 0.0
            reached = abs(self._target - self._goal_width) < 1e-9
            if self._action in ("move", "homing"):
                if reached and abs(self.width() - self._goal_width) < self.MOVE_TOLERANCE:
                    self._finish(True)
                elif reached and self._stalled_for > 10 * self.STALL_TIME:
                    self._finish(False, f"fingers blocked at {self.width():.4f} m")
            elif self._action == "grasp":
                blocked = self._stalled_for > self.STALL_TIME and self.width() > self._target + 0.002
                if blocked or (reached and self._stalled_for > self.STALL_TIME):
                    d = self.width()
                    inner, outer = self._eps
                    ok = self._grasp_width - inner < d < self._grasp_width + outer
                    self.grasped = ok
                    self._finish(
                        ok,
                        ""
                        if ok
                        else f"grasped width {d:.4f} m outside "
                        f"({self._grasp_width - inner:.4f}, {self._grasp_width + outer:.4f})",
                    )
                    # Keep squeezing with the grasp force after the action ends (as the Hand does).
                    self._target = 0.0
                    self._hold(self._grasp_force)
        self.data.ctrl[self.actuator] = max(self._target, 0.0) / 2.0
        self.data.ctrl[self.force_actuator] = -2.0 * self._holding_force
