"""What the sim runner reports: its faults' names, a joint-state sample, the truth about each
fruit, and its running counts (fruitpack.sim.runner)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from fruitpack.sim.damage import FruitDamage

FAULTS = (
    "freeze_camera",
    "stop_joint_states",
    "nan_depth",
    "zero_depth",
    "slip_held_fruit",
    # applied where the frames are published (sim_node): no frames at all, frames without
    # camera_info, frames stamped CAMERA_STAMP_SHIFT_S in the past or in the future
    "stop_camera",
    "drop_camera_info",
    "stale_camera_stamps",
    "future_camera_stamps",
    # the tray's first ArUco marker covered (plain white), as by a leaf or a hand
    "hide_tray_marker",
    # colour and depth published under encodings that do not match their data (sim_node)
    "wrong_camera_encodings",
    # on: every fruit the loop has put on the tray (one that came from the crate) knocked off it
    # onto the table beside it, once, as by a sleeve or a fruit rolling out
    "knock_placed_fruit_off",
)
CAMERA_STAMP_SHIFT_S = 5.0
MOVING_JOINT_SPEED = 1e-4  # rad/s: a commanded joint velocity above this moves the arm


@dataclass
class JointStateSample:
    stamp: float
    names: list[str]
    position: np.ndarray
    velocity: np.ndarray
    effort: np.ndarray


@dataclass
class FruitTruth:
    id: int
    kind: str
    position: np.ndarray
    quat_wxyz: np.ndarray
    location: str  # crate | tray | reject | gripper | table | floor | other
    cell: tuple | None = None
    damage: FruitDamage | None = None  # grip force and impacts since the scene was installed
    # A graded kind's (sim.defects.graded_truth): its grade, whether it carries a defect, and
    # whether it lies best side up now; "" and False for a kind without a standard.
    grade: str = ""
    defective: bool = False
    best_side_up: bool = False


@dataclass
class RunnerStats:
    steps: int = 0
    lockstep_misses: int = 0
    rejected_commands: int = 0
    refused_in_reflex: int = 0  # valid commands refused while the arm waited for error recovery
    arm_contact_steps: int = 0  # steps with the arm, hand or camera (not the fingers) touching the workcell
    last_arm_contact: str = ""  # "robot geom / workcell geom" of the latest such contact
    faults: dict[str, bool] = field(default_factory=lambda: {f: False for f in FAULTS})
