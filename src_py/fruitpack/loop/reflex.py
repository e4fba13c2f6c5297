"""What the loop knows of the robot's collision reflex, from franka_state_controller's
robot_mode (ROS-free: the node feeds it each FrankaState's mode and error flags).

A reflex during a motion fails the attempt with reason `reflex` (SPEC additions): the robot
stopped on a collision, and nothing it was doing can be trusted to have finished. The loop then
recovers through franka_control's error_recovery and goes on."""

from __future__ import annotations

import threading

from fruitpack.loop.errors import ReflexStop, StepFailed  # noqa: F401 (ReflexStop: the nodes' import)

REFLEX_MODE = 4  # franka_msgs/FrankaState.ROBOT_MODE_REFLEX


class ReflexWatch:
    def __init__(self):
        self._lock = threading.Lock()
        self.mode: int | None = None
        self.count = 0  # transitions into REFLEX seen
        self.cause = ""

    def update(self, mode: int, joint_reflex: bool = False, cartesian_reflex: bool = False) -> bool:
        """Take one robot state; True when it is a new reflex."""
        with self._lock:
            new = mode == REFLEX_MODE and self.mode != REFLEX_MODE
            self.mode = int(mode)
            if new:
                self.count += 1
                kinds = [k for k, on in (("joint_reflex", joint_reflex), ("cartesian_reflex", cartesian_reflex)) if on]
                self.cause = ", ".join(kinds) or "reflex"
            return new

    @property
    def in_reflex(self) -> bool:
        return self.mode == REFLEX_MODE

    def since(self, count: int) -> bool:
        """A reflex happened after the watch stood at `count`, or the robot is in one now."""
        with self._lock:
            return self.count != count or self.mode == REFLEX_MODE

    def reason(self, what: str) -> str:
        return f"collision reflex ({self.cause}) during the {what}"
