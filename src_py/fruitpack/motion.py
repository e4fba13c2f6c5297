"""The C++ motion planner (fruitpack._core.MotionPlanner) assembled from the one source of
each fact: the URDF, the hand-eye calibration, the workcell's boxes, the gripper geometry and
the motion parameters of fruitpack.yaml."""

from __future__ import annotations

import numpy as np

from fruitpack import _core, paths
from fruitpack.config import load_config
from fruitpack.robot.params import R_LINK_TO_OPTICAL, camera_mount_matrix, load_gripper_params, load_robot_params
from fruitpack.workcell import static_boxes, workcell_geometry


def tcp_to_camera(urdf: str | None = None, mount: np.ndarray | None = None) -> np.ndarray:
    """panda_hand_tcp -> camera_color_optical_frame: (link8 -> tcp)^-1 * mount * optical."""
    urdf = urdf or paths.URDF_PATH.read_text()
    q = load_robot_params().ready_pose
    T_link8 = _core.RobotKinematics(urdf, "panda_link0", "panda_link8").forward(q)
    T_tcp = _core.RobotKinematics(urdf, "panda_link0", "panda_hand_tcp").forward(q)
    T_mount = camera_mount_matrix() if mount is None else mount.copy()
    T_mount[:3, :3] = T_mount[:3, :3] @ R_LINK_TO_OPTICAL
    return np.linalg.inv(np.linalg.inv(T_link8) @ T_tcp) @ T_mount


def motion_options(config: dict | None = None) -> _core.MotionOptions:
    """MotionOptions from fruitpack.yaml's motion section (`config`: a whole fruitpack.yaml
    mapping; default the file's), by the core's list of configured fields, with the clearance
    height from the workcell and the fingers' opening from the gripper."""
    cfg = (config or load_config())["motion"]
    o = _core.MotionOptions()
    o.update({name: cfg[name] for name in _core.MotionOptions.configured_names()})
    o.clearance_height = _core.clearance_height(workcell_geometry(), float(cfg["clearance_above_rim"]))
    o.gripper_opening = load_gripper_params().max_opening
    return o


def make_motion_planner(options: _core.MotionOptions | None = None) -> _core.MotionPlanner:
    """The planner as fruitpack.yaml's motion section configures it, with the description's joint
    acceleration and jerk limits for retiming (panda_kinematics.yaml)."""
    urdf = paths.URDF_PATH.read_text()
    robot = load_robot_params()
    return _core.MotionPlanner(
        urdf,
        tcp_to_camera(urdf),
        [tuple(b) for b in static_boxes()],
        options or motion_options(),
        _core.IlqrOptions(),
        robot.acceleration_max,
        robot.jerk_max,
    )


def back_off_plan(
    states: np.ndarray, from_knot: float, distance: float, kinematics: _core.RobotKinematics
) -> np.ndarray:
    """Joint states that take the arm back along an executed plan's path, from where it stopped
    (`from_knot`, fractional) through the earlier knots until the TCP has gone `distance` back
    (or the plan's start; the last step cut to the distance): an approach stopped on contact
    leaves off the pressure it made the way it came, with no new path to check. Run at the
    plan's dt, knot for knot."""
    states = np.asarray(states, dtype=float)
    if states.ndim != 2 or len(states) < 2:
        raise ValueError("back_off_plan needs a plan of at least two states")
    if not np.isfinite(from_knot) or distance <= 0:
        raise ValueError("back_off_plan needs a finite knot and a positive distance")
    k = float(np.clip(from_knot, 0.0, len(states) - 1))
    lo = int(np.floor(k))
    hi = min(lo + 1, len(states) - 1)
    start = states[lo] + (k - lo) * (states[hi] - states[lo])
    out, gone = [start], 0.0
    tcp = kinematics.forward(start)[:3, 3]
    for j in range(lo if k > lo else lo - 1, -1, -1):
        p = kinematics.forward(states[j])[:3, 3]
        step = float(np.linalg.norm(p - tcp))
        if gone + step >= distance and step > 0:
            f = (distance - gone) / step  # along the knot's step, nearly straight over a few mm
            out.append(out[-1] + f * (states[j] - out[-1]))
            break
        gone += step
        out.append(states[j])
        tcp = p
    return np.array(out)
