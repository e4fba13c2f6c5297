"""The inspection station in the simulation (workcell.yaml inspection): a fruit held at the hold
point with the fingers closing along world y, seen by the fixed inspection cameras.

`hold` puts a fruit there as a top-down grasp would carry it: the grasp's yaw about the vertical
is the only turn between the crate and the station (the hand keeps its approach straight down),
so the fruit's up stays up and its turn about the vertical is the hand's. Kinematic: the hand and
the fruit are placed, the fingers set to the fruit's width, and the scene is rendered, with no
step of the physics (the evaluation's way, `fruitpack eval-grading`; the loop carries the fruit
there through ROS)."""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from fruitpack.robot.transforms import mat_to_quat, quaternion_to_matrix
from fruitpack.workcell import R_STATION, load_workcell

CAMERA_PREFIX = "inspect_"


def inspection_cameras() -> list[str]:
    """The MuJoCo names of the inspection cameras."""
    return [CAMERA_PREFIX + n for n in load_workcell()["inspection"]["cameras"]]


def top_down_grasp(yaw: float) -> np.ndarray:
    """Rotation of a TCP approaching straight down, its closing axis turned by yaw from world y."""
    c, s = np.cos(yaw), np.sin(yaw)
    Rz = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    return Rz @ R_STATION


def hold(world, fruit: int, grasp_yaw: float, fruit_quat_wxyz=None) -> np.ndarray:
    """Put the free hand (SimWorld robot="free_hand") at the station holding fruit `fruit`,
    which lay in the crate at fruit_quat_wxyz (default: as it lies now) and was grasped from
    above with the closing axis at grasp_yaw. Returns the fruit's rotation at the station."""
    if world.robot_kind != "free_hand":
        raise ValueError("the station is rendered with SimWorld(..., robot='free_hand')")
    model, data = world.model, world.data
    q = world.fruit_quats()[fruit] if fruit_quat_wxyz is None else np.asarray(fruit_quat_wxyz, float)
    w, x, y, z = q
    R_crate = quaternion_to_matrix([x, y, z, w])
    R_hold = R_STATION @ top_down_grasp(grasp_yaw).T @ R_crate
    hold_point = np.asarray(load_workcell()["inspection"]["hold_point"], float)
    body = world.fruit_body_ids[fruit]
    adr = model.jnt_qposadr[model.body_jntadr[body]]
    data.qpos[adr : adr + 3] = hold_point
    data.qpos[adr + 3 : adr + 7] = mat_to_quat(R_hold)
    _place_hand(world, hold_point, _width_along(world, fruit, R_hold, [0.0, 1.0, 0.0]))
    mujoco.mj_forward(model, data)
    return R_hold


def _width_along(world, fruit: int, R: np.ndarray, axis) -> float:
    """The fruit's extent along a world axis at rotation R (its geoms' vertices or half-axes)."""
    from fruitpack.sim.mjcf_fruit import field_vertices

    f = world.scene.fruits[fruit]
    if f.shape and f.kind != "banana":
        v = field_vertices(f) @ R.T
        span = v @ np.asarray(axis, float)
        return float(span.max() - span.min())
    # An ellipsoid's extent along unit axis a: 2 sqrt(sum (half_i * (R^T a)_i)^2).
    local = R.T @ np.asarray(axis, float)
    return float(2.0 * np.sqrt(np.sum((np.asarray(f.size) * local) ** 2)))


def _place_hand(world, tcp_position, width: float):
    from fruitpack.robot.params import load_gripper_params

    model, data = world.model, world.data
    g = load_gripper_params()
    pos = np.asarray(tcp_position, float) - R_STATION[:, 2] * g.tcp_z
    quat = mat_to_quat(R_STATION)
    target = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "hand_target")
    data.mocap_pos[model.body_mocapid[target]] = pos
    data.mocap_quat[model.body_mocapid[target]] = quat
    free = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, "hand_free")
    a = model.jnt_qposadr[free]
    data.qpos[a : a + 3] = pos
    data.qpos[a + 3 : a + 7] = quat
    half = min(width + 0.001, g.max_opening) / 2.0
    for name in ("panda_finger_joint1", "panda_finger_joint2"):
        j = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)
        data.qpos[model.jnt_qposadr[j]] = half


@dataclass
class FruitView:
    """One look at a fruit: the frame, and where the pipeline would put the fruit and the hand."""

    frame: object  # sim.camera.Frame (with instances and geoms)
    camera: str
    centre: np.ndarray  # the fruit's centre in world as the pipeline estimates it
    R_world_hand: np.ndarray  # the hand's rotation the skin map is kept in


def centre_from_depth(frame, fruit: int, radius: float) -> np.ndarray | None:
    """The fruit's centre from its visible depth pixels: their centroid, pushed back along the
    view by 2r/3 (pixels sample the visible cap by its projected area, whose centroid lies 2r/3
    in front of a sphere's centre; less of the cap shows where neighbours hide it)."""
    mask = (frame.instances == fruit + 1) & (frame.depth > 0)
    if mask.sum() < 20:
        return None
    rows, cols = np.nonzero(mask)
    z = frame.depth[rows, cols]
    k = frame.intrinsics
    p_cam = np.column_stack([(cols - k.cx) * z / k.fx, (rows - k.cy) * z / k.fy, z])
    c = p_cam.mean(axis=0)
    c = c + (2.0 / 3.0) * radius * c / np.linalg.norm(c)
    T = frame.camera_pose
    return T[:3, :3] @ c + T[:3, 3]


def fruit_views(world, fruit: int, grasp_yaw: float, crate_camera: str = "top_view") -> tuple[list[FruitView], float]:
    """The crate's top view of a fruit, then the station's views of it held as a top-down grasp
    at grasp_yaw would hold it; and the radius the pipeline would take for it (half the finger
    opening). The fruit is put back where it lay afterwards."""
    from fruitpack.robot.transforms import quaternion_to_matrix

    data = world.data
    saved = data.qpos.copy()
    w, x, y, z = world.fruit_quats()[fruit]
    R_crate = quaternion_to_matrix([x, y, z, w])
    R_grasp = top_down_grasp(grasp_yaw)
    radius = 0.5 * _width_along(world, fruit, R_crate, R_grasp[:, 1])
    views = []
    park_hand(world)
    top = world.render(crate_camera)
    centre = centre_from_depth(top, fruit, radius)
    if centre is not None:
        views.append(FruitView(top, crate_camera, centre, R_grasp))
    hold(world, fruit, grasp_yaw)
    hold_point = np.asarray(load_workcell()["inspection"]["hold_point"], float)
    for cam in inspection_cameras():
        views.append(FruitView(world.render(cam), cam, hold_point, R_STATION))
    data.qpos[:] = saved
    park_hand(world)
    return views, radius


PARKED_TCP = (0.0, 0.9, 0.6)  # m, world: off the table's side, out of every camera's view


def park_hand(world):
    """The free hand out of the way of every view (open, nothing in it)."""
    from fruitpack.robot.params import load_gripper_params

    _place_hand(world, PARKED_TCP, load_gripper_params().max_opening)
    mujoco.mj_forward(world.model, world.data)
