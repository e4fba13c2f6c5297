"""The Panda's collision reflex, as franka_control configures it, for the simulated arm.

A real Panda estimates the external joint torques (tau_ext_hat_filtered) and the external
wrench at its stiffness frame (K_F_ext_hat_K); when a component passes its upper collision
threshold the robot stops in REFLEX mode, refuses motion, and waits for an error recovery
(franka_msgs' ErrorRecovery action). This module holds that logic ROS-free; the sim runner
feeds it the external torques MuJoCo's contacts put on the arm, and the sim node publishes
its state as franka_state_controller does."""

from __future__ import annotations

import enum
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

from fruitpack import paths

FRANKA_CONTROL_CONFIG = paths.CATKIN_SRC / "fruitpack_control" / "config" / "franka_control.yaml"
# The estimate is low-pass filtered before the thresholds, as tau_ext_hat_filtered is: a
# MuJoCo contact resolves an impact within a 1 ms step, where a real one spreads over
# milliseconds, and an unfiltered spike would stop the arm on every fruit it brushes.
ESTIMATE_TIME_CONSTANT_S = 0.005


def torque_limited_command(
    v_cmd: np.ndarray, qd: np.ndarray, gravity: np.ndarray, kv: np.ndarray, limit: np.ndarray
) -> np.ndarray:
    """The velocity servo's setpoint such that the joint's whole motor torque, servo
    kv (v - qd) plus the gravity load it holds, stays within +-limit: where the servo would ask
    for more, the setpoint is moved to ask for exactly the limit. The servo itself stays
    unclamped (so the integrator keeps its damping implicit, and stable); over the step the
    torque only shrinks from that value as the joint speeds towards the setpoint."""
    total = kv * (v_cmd - qd) + gravity
    return qd + (np.clip(total, -limit, limit) - gravity) / kv


class RobotMode(enum.IntEnum):
    """franka_msgs/FrankaState.robot_mode."""

    OTHER = 0
    IDLE = 1
    MOVE = 2
    GUIDING = 3
    REFLEX = 4
    USER_STOPPED = 5
    AUTOMATIC_ERROR_RECOVERY = 6


@dataclass(frozen=True)
class CollisionThresholds:
    joint_contact: np.ndarray  # (7,) Nm: contact flags
    joint_collision: np.ndarray  # (7,) Nm: reflex
    cartesian_contact: np.ndarray  # (6,) N, Nm
    cartesian_collision: np.ndarray  # (6,) N, Nm

    @staticmethod
    def from_config(path: Path | None = None) -> CollisionThresholds:
        raw = yaml.safe_load(paths.require(Path(path or FRANKA_CONTROL_CONFIG)).read_text())["collision_config"]

        def vec(key: str, n: int) -> np.ndarray:
            v = np.asarray(raw[key], dtype=float)
            if v.shape != (n,) or not np.all(np.isfinite(v)) or np.any(v <= 0):
                raise ValueError(f"collision_config.{key} needs {n} positive values, got {raw[key]}")
            return v

        # The nominal lists (the robot's accelerating phases use the *_acceleration ones;
        # franka_control's defaults make both equal, so one pair stands for both here).
        return CollisionThresholds(
            vec("lower_torque_thresholds_nominal", 7),
            vec("upper_torque_thresholds_nominal", 7),
            vec("lower_force_thresholds_nominal", 6),
            vec("upper_force_thresholds_nominal", 6),
        )


@dataclass
class SafetyState:
    """What franka_state_controller publishes of the safety side, one sample."""

    robot_mode: RobotMode
    tau_ext: np.ndarray  # (7,) filtered external joint torques, Nm
    wrench_ext: np.ndarray  # (6,) filtered external wrench at the TCP, world axes: N, Nm
    joint_contact: np.ndarray  # (7,) 1.0 where over the lower threshold
    joint_collision: np.ndarray  # (7,) 1.0 where over the upper threshold at the last reflex
    cartesian_contact: np.ndarray
    cartesian_collision: np.ndarray
    joint_reflex: bool  # current_errors
    cartesian_reflex: bool
    reflexes: int  # since the start


class CollisionReflex:
    """Filters the external torques and wrench and decides REFLEX. `update` once a sim step;
    `recover` is the ErrorRecovery action's effect (it always succeeds, as on the robot: if the
    contact is still there, the next update trips the reflex again)."""

    def __init__(self, thresholds: CollisionThresholds, dt: float, time_constant: float = ESTIMATE_TIME_CONSTANT_S):
        if dt <= 0 or time_constant < 0:
            raise ValueError("the step must be positive and the filter's time constant non-negative")
        self.thresholds = thresholds
        self.alpha = 1.0 if time_constant == 0 else dt / (time_constant + dt)
        self.tau_ext = np.zeros(7)
        self.wrench_ext = np.zeros(6)
        self.in_reflex = False
        self.reflexes = 0
        self.cause = ""
        self._joint_collision = np.zeros(7)
        self._cartesian_collision = np.zeros(6)
        self._errors = (False, False)

    def update(self, tau_ext: np.ndarray, wrench_ext: np.ndarray) -> str | None:
        """Take one step's raw external torques and wrench; returns the cause when this step
        trips a reflex, else None."""
        a = self.alpha
        self.tau_ext += a * (np.asarray(tau_ext, dtype=float) - self.tau_ext)
        self.wrench_ext += a * (np.asarray(wrench_ext, dtype=float) - self.wrench_ext)
        if self.in_reflex:
            return None
        joint = np.abs(self.tau_ext) > self.thresholds.joint_collision
        cart = np.abs(self.wrench_ext) > self.thresholds.cartesian_collision
        if not (joint.any() or cart.any()):
            return None
        self.in_reflex = True
        self.reflexes += 1
        self._joint_collision = joint.astype(float)
        self._cartesian_collision = cart.astype(float)
        self._errors = (bool(joint.any()), bool(cart.any()))
        if joint.any():
            j = int(np.argmax(np.abs(self.tau_ext) / self.thresholds.joint_collision))
            self.cause = (
                f"joint_reflex: joint {j + 1} external torque {self.tau_ext[j]:+.1f} Nm over "
                f"{self.thresholds.joint_collision[j]:.0f}"
            )
        else:
            k = int(np.argmax(np.abs(self.wrench_ext) / self.thresholds.cartesian_collision))
            axis = ("Fx", "Fy", "Fz", "Tx", "Ty", "Tz")[k]
            self.cause = (
                f"cartesian_reflex: {axis} {self.wrench_ext[k]:+.1f} over {self.thresholds.cartesian_collision[k]:.0f}"
            )
        return self.cause

    def observe(self, tau_ext: np.ndarray, wrench_ext: np.ndarray) -> None:
        """Report this estimate as it is, unfiltered and without a reflex (the reflex is off)."""
        self.tau_ext[:], self.wrench_ext[:] = tau_ext, wrench_ext

    def recover(self) -> None:
        self.in_reflex = False
        self._errors = (False, False)

    def state(self) -> SafetyState:
        # Under franka_control a controller always runs, so the robot is in MOVE unless stopped.
        mode = RobotMode.REFLEX if self.in_reflex else RobotMode.MOVE
        return SafetyState(
            mode,
            self.tau_ext.copy(),
            self.wrench_ext.copy(),
            (np.abs(self.tau_ext) > self.thresholds.joint_contact).astype(float),
            self._joint_collision.copy(),
            (np.abs(self.wrench_ext) > self.thresholds.cartesian_contact).astype(float),
            self._cartesian_collision.copy(),
            self._errors[0],
            self._errors[1],
            self.reflexes,
        )
