"""Robot and gripper parameters, read from the description package's YAML files.

These YAML files are the single source of the robot's figures: the URDF is generated from
them, and everything else (KDL in C++, robot_state_publisher, the simulation) reads the URDF
or these same parameters.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

from fruitpack import paths
from fruitpack.robot.transforms import quaternion_to_matrix, rot_x, rot_z


@dataclass(frozen=True)
class Capsule:
    p0: np.ndarray
    p1: np.ndarray
    radius: float

    @property
    def length(self) -> float:
        return float(np.linalg.norm(self.p1 - self.p0))


@dataclass(frozen=True)
class RobotParams:
    arm_id: str
    dh_modified: np.ndarray  # (7, 3): a, d, alpha
    flange: np.ndarray  # (3,): a, d, alpha
    hand_yaw_on_flange: float
    joint_names: list[str]
    position_min: np.ndarray
    position_max: np.ndarray
    velocity_max: np.ndarray
    acceleration_max: np.ndarray
    jerk_max: np.ndarray
    effort_max: np.ndarray
    ready_pose: np.ndarray
    link_mass: np.ndarray
    collision_capsules: dict[str, list[Capsule]]

    @property
    def dof(self) -> int:
        return len(self.joint_names)

    def link_name(self, i: int) -> str:
        return f"{self.arm_id}_link{i}"


@dataclass(frozen=True)
class Box:
    center: np.ndarray
    size: np.ndarray


@dataclass(frozen=True)
class GripperParams:
    max_opening: float
    finger_mount_z: float
    finger_speed_max: float
    finger_force_max: float
    finger_length: float
    finger_width: float
    finger_thickness: float
    pad_thickness: float
    pad_length: float
    finger_mass: float
    hand_box: Box
    hand_mass: float
    camera_housing: Box
    camera_mass: float

    @property
    def tcp_z(self) -> float:
        """panda_hand -> panda_hand_tcp along z: the centre of the pads' contact patch."""
        return self.finger_mount_z + self.finger_length - self.pad_length / 2.0

    @property
    def fingertip_below_tcp(self) -> float:
        """How far the fingertips reach below panda_hand_tcp along z."""
        return self.finger_mount_z + self.finger_length - self.tcp_z


def _load_yaml(path: Path) -> dict:
    with open(paths.require(path)) as f:
        return yaml.safe_load(f)


def _vec(values, n: int | None = None) -> np.ndarray:
    arr = np.asarray(values, dtype=float)
    if n is not None and arr.shape != (n,):
        raise ValueError(f"expected {n} values, got {arr.shape}")
    return arr


def load_robot_params(path: Path | None = None) -> RobotParams:
    raw = _load_yaml(path or paths.DESCRIPTION_CONFIG / "panda_kinematics.yaml")
    names = list(raw["joint_names"])
    n = len(names)
    dh = np.array([[row["a"], row["d"], row["alpha"]] for row in raw["dh_modified"]], dtype=float)
    if dh.shape != (n, 3):
        raise ValueError(f"dh_modified has {dh.shape[0]} rows for {n} joints")
    capsules = {
        link: [Capsule(_vec(c["p0"], 3), _vec(c["p1"], 3), float(c["radius"])) for c in caps]
        for link, caps in raw["collision_capsules"].items()
    }
    params = RobotParams(
        arm_id=raw["arm_id"],
        dh_modified=dh,
        flange=_vec([raw["flange"][k] for k in ("a", "d", "alpha")], 3),
        hand_yaw_on_flange=float(raw["hand_yaw_on_flange"]),
        joint_names=names,
        position_min=_vec(raw["position_min"], n),
        position_max=_vec(raw["position_max"], n),
        velocity_max=_vec(raw["velocity_max"], n),
        acceleration_max=_vec(raw["acceleration_max"], n),
        jerk_max=_vec(raw["jerk_max"], n),
        effort_max=_vec(raw["effort_max"], n),
        ready_pose=_vec(raw["ready_pose"], n),
        link_mass=_vec(raw["link_mass"], n + 1),
        collision_capsules=capsules,
    )
    if np.any(params.position_min >= params.position_max):
        raise ValueError("position_min must be below position_max for every joint")
    if np.any(params.ready_pose < params.position_min) or np.any(params.ready_pose > params.position_max):
        raise ValueError("ready_pose is outside the joint limits")
    return params


def _box(raw: dict) -> Box:
    return Box(center=_vec(raw["center"], 3), size=_vec(raw["size"], 3))


def load_gripper_params(path: Path | None = None) -> GripperParams:
    raw = _load_yaml(path or paths.DESCRIPTION_CONFIG / "gripper.yaml")
    finger = raw["finger"]
    params = GripperParams(
        max_opening=float(raw["max_opening"]),
        finger_mount_z=float(raw["finger_mount_z"]),
        finger_speed_max=float(raw["finger_speed_max"]),
        finger_force_max=float(raw["finger_force_max"]),
        finger_length=float(finger["length"]),
        finger_width=float(finger["width"]),
        finger_thickness=float(finger["thickness"]),
        pad_thickness=float(finger["pad_thickness"]),
        pad_length=float(finger["pad_length"]),
        finger_mass=float(finger["mass"]),
        hand_box=_box(raw["hand_box"]),
        hand_mass=float(raw["hand_mass"]),
        camera_housing=_box(raw["camera_housing"]),
        camera_mass=float(raw["camera_housing"]["mass"]),
    )
    if not 0.0 < params.pad_length <= params.finger_length:
        raise ValueError("finger.pad_length must be in (0, finger.length]")
    return params


def load_hand_eye(path: Path | None = None) -> dict:
    """The hand-eye calibration YAML: parent/child frames, translation, quaternion (x y z w)."""
    raw = _load_yaml(path or paths.DESCRIPTION_CONFIG / "hand_eye_calibration.yaml")
    raw["translation"] = _vec(raw["translation"], 3)
    raw["rotation"] = _vec(raw["rotation"], 4)
    return raw


# camera_link -> camera_color_optical_frame (realsense2_camera's fixed rotation, RPY -pi/2, 0, -pi/2).
R_LINK_TO_OPTICAL = rot_z(-np.pi / 2) @ rot_x(-np.pi / 2)


def camera_mount_matrix(true_mount_offset: np.ndarray | None = None) -> np.ndarray:
    """4x4 pose of camera_link in panda_link8: the calibration YAML, optionally perturbed by
    a 4x4 offset (the sim's true mount may differ from the nominal calibration)."""
    cal = load_hand_eye()
    T = np.eye(4)
    T[:3, :3] = quaternion_to_matrix(cal["rotation"])
    T[:3, 3] = cal["translation"]
    if true_mount_offset is not None:
        T = T @ true_mount_offset
    return T
