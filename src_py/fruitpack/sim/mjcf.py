"""MJCF of the whole workcell: the Panda converted from the URDF (the one robot description),
the wrist camera at its true mount, table, crate, tray with ArUco markers, lights and fruit."""

from __future__ import annotations

import xml.etree.ElementTree as ET

import cv2
import numpy as np

from fruitpack import paths
from fruitpack.robot.params import R_LINK_TO_OPTICAL, camera_mount_matrix, load_gripper_params, load_robot_params
from fruitpack.robot.transforms import mat_to_quat, rot_x
from fruitpack.sim.mjcf_fruit import fruit_body, fruit_pad_pairs
from fruitpack.sim.mjcf_robot import WORLD_CONAFFINITY, WORLD_CONTYPE, attr, find_body, free_hand_bodies, robot_bodies
from fruitpack.sim.scene import SceneSpec
from fruitpack.workcell import inspection_camera_pose, load_workcell, static_boxes, tray, view_pose

NOSLIP_ITERATIONS, IMPRATIO = 10, 5

# A MuJoCo camera looks along its -z with +y up: optical frame turned by pi about x.
R_OPTICAL_TO_MJCAM = rot_x(np.pi)


# --------------------------------------------------------------------------- robot from URDF


# --------------------------------------------------------------------------- workcell


def _box(parent, name, center, size, rgba, **extra):
    # Rigid furniture: a stiffer contact than the fruit's, taking precedence, so fruit wedged
    # against a wall by the pile does not sink into it.
    attrs = {
        "name": name,
        "type": "box",
        "pos": attr(center),
        "size": attr(np.asarray(size) / 2),
        "rgba": attr(rgba),
        "contype": str(WORLD_CONTYPE),
        "conaffinity": str(WORLD_CONAFFINITY),
        "priority": "2",
        "solref": "0.003 1",
        "solimp": "0.95 0.99 0.001",
    }
    attrs.update({k: str(v) for k, v in extra.items()})
    return ET.SubElement(parent, "geom", attrs)


def marker_png(marker_id: int, dictionary: str, pixels: int = 240) -> bytes:
    aruco = cv2.aruco
    dic = aruco.getPredefinedDictionary(getattr(aruco, dictionary))
    img = aruco.generateImageMarker(dic, marker_id, pixels)
    ok, png = cv2.imencode(".png", cv2.cvtColor(img, cv2.COLOR_GRAY2RGB))
    assert ok
    return png.tobytes()


def _workcell(root: ET.Element, worldbody: ET.Element, assets: dict[str, bytes], cell=None):
    """The table, floor, crate and tray; `cell` (sim.realism.CellDraw) puts the crate and tray
    at their true poses, off workcell.yaml's."""
    wc = load_workcell()
    table = next((pose, half) for name, pose, half in static_boxes() if name == "table")
    _box(worldbody, "table", table[0][:3, 3], 2 * table[1], [0.45, 0.45, 0.47, 1])
    # The floor, a table's height below, catches whatever falls off.
    ET.SubElement(
        worldbody,
        "geom",
        name="floor",
        type="plane",
        size="3 3 0.1",
        rgba="0.3 0.3 0.32 1",
        pos=attr([0.0, 0.0, -float(wc["floor_depth"])]),
        contype=str(WORLD_CONTYPE),
        conaffinity=str(WORLD_CONAFFINITY),
    )

    col = wc["crate"]["colour"] + [1]
    T_crate = np.eye(4) if cell is None else cell.crate_transform()
    for name, pose, half in static_boxes():
        if name.startswith("crate/"):
            true_pose = T_crate @ pose
            _box(worldbody, name, true_pose[:3, 3], 2 * half, col, quat=attr(mat_to_quat(true_pose[:3, :3])))

    if "reject_bin" in wc:  # where the loop's rejects go (loop.grading)
        rcol = wc["reject_bin"]["colour"] + [1]
        for name, pose, half in static_boxes():
            if name.startswith("reject_bin/"):
                _box(worldbody, name, pose[:3, 3], 2 * half, rcol)

    tr = tray() if cell is None else cell.true_tray()
    tcol = wc["tray"]["colour"] + [1]
    body = ET.SubElement(
        worldbody, "body", name="tray", pos=attr([*tr.center_xy, 0.0]), quat=attr(mat_to_quat(tr.rotation()))
    )
    sx, sy = tr.size_xy
    _box(body, "tray/plate", [0, 0, tr.plate / 2], [sx, sy, tr.plate], tcol)
    rz = tr.plate + tr.rim_height / 2
    for r in range(tr.rows + 1):
        y = (r - tr.rows / 2) * tr.pitch
        _box(body, f"tray/rim_row{r}", [0, y, rz], [sx, tr.rim_width, tr.rim_height], tcol)
    for k in range(tr.cols + 1):
        x = (k - tr.cols / 2) * tr.pitch
        _box(body, f"tray/rim_col{k}", [x, 0, rz], [tr.rim_width, sy, tr.rim_height], tcol)
    asset = root.find("asset")
    dictionary = wc["tray"]["markers"]["dictionary"]
    board = tr.marker_size + 2 * tr.marker_margin
    top = tr.plate + tr.rim_height
    for row, colm, mid in tr.marker_cells:
        cc = tr.cell_center_local(row, colm)
        _box(
            body,
            f"tray/marker_board{mid}",
            [cc[0], cc[1], tr.plate + tr.rim_height / 2],
            [board, board, tr.rim_height],
            [1, 1, 1, 1],
        )
        fname = f"aruco_{mid}.png"
        assets[fname] = marker_png(mid, dictionary)
        ET.SubElement(asset, "texture", name=f"aruco{mid}", type="2d", file=fname)
        ET.SubElement(
            asset,
            "material",
            name=f"aruco{mid}",
            texture=f"aruco{mid}",
            specular="0",
            shininess="0",
            reflectance="0",
            emission="0.25",
        )
        # Visual-only plane (a plane collides as a half-space, so it never collides here).
        ET.SubElement(
            body,
            "geom",
            name=f"tray/marker{mid}",
            type="plane",
            material=f"aruco{mid}",
            pos=attr([cc[0], cc[1], top + 0.0005]),
            size=attr([tr.marker_size / 2, tr.marker_size / 2, 0.01]),
            contype="0",
            conaffinity="0",
            group="2",
        )


def _calibration_board(root: ET.Element, worldbody: ET.Element, assets: dict[str, bytes]):
    """The hand-eye calibration board of workcell.yaml, visual only (it collides with nothing)."""
    from fruitpack.calibration.board import BOARD_THICKNESS, CalibrationBoard

    board = CalibrationBoard.from_config()
    ok, png = cv2.imencode(".png", cv2.cvtColor(board.image(), cv2.COLOR_GRAY2RGB))
    assert ok
    assets["calibration_board.png"] = png.tobytes()
    asset = root.find("asset")
    ET.SubElement(asset, "texture", name="calibration_board", type="2d", file="calibration_board.png")
    ET.SubElement(
        asset,
        "material",
        name="calibration_board",
        texture="calibration_board",
        specular="0",
        shininess="0",
        reflectance="0",
        emission="0.25",
    )
    T = board.world_pose(BOARD_THICKNESS)
    ET.SubElement(
        worldbody,
        "geom",
        name="calibration_board",
        type="plane",
        material="calibration_board",
        pos=attr(T[:3, 3]),
        size=attr([*(board.size / 2), 0.01]),
        contype="0",
        conaffinity="0",
        group="2",
    )


def _camera(parent: ET.Element, name: str, pos, R_optical: np.ndarray, fovy: float):
    ET.SubElement(
        parent,
        "camera",
        name=name,
        pos=attr(pos),
        quat=attr(mat_to_quat(R_optical @ R_OPTICAL_TO_MJCAM)),
        fovy=attr([fovy]),
    )


def _inspection_station(worldbody: ET.Element, wc: dict, fovy: float):
    """The fixed inspection cameras (workcell.yaml inspection), each in a housing on the table
    (visual only: the arm never comes down there, and the planner does not know them)."""
    housing = np.asarray(wc["inspection"]["housing"], float)
    for name in wc["inspection"]["cameras"]:
        T = inspection_camera_pose(name)
        _camera(worldbody, f"inspect_{name}", T[:3, 3], T[:3, :3], fovy)
        centre = [T[0, 3], T[1, 3], housing[2] / 2]
        ET.SubElement(
            worldbody,
            "geom",
            name=f"inspect_{name}/housing",
            type="box",
            pos=attr(centre),
            size=attr(housing / 2),
            rgba="0.15 0.15 0.17 1",
            contype="0",
            conaffinity="0",
            group="2",
        )


# --------------------------------------------------------------------------- fruit


# --------------------------------------------------------------------------- assembly


def build_mjcf(
    scene: SceneSpec,
    true_mount_offset: np.ndarray | None = None,
    timestep: float = 0.001,
    robot: str = "arm",
    calibration_board: bool = False,
    cell=None,
) -> tuple[str, dict[str, bytes]]:
    """MJCF text and its in-memory assets for one scene, with the Panda (`arm`) or only its
    hand floating free (`free_hand`, for grasp trials), and optionally the hand-eye
    calibration board on the table. `cell` (sim.realism.CellDraw, the field profile) moves
    the crate, tray and camera mount to their true poses."""
    if robot not in ("arm", "free_hand"):
        raise ValueError(f"robot must be 'arm' or 'free_hand', not '{robot}'")
    wc = load_workcell()
    cam = wc["camera"]
    root = ET.Element("mujoco", model=f"fruitpack_{scene.fruit}_{scene.count}_{scene.seed}")
    ET.SubElement(root, "compiler", angle="radian", autolimits="true")
    # noslip_iterations: without them the soft contacts let a grip creep at 80 % of its friction
    # cone; with them the slip threshold is the cone's within 20 % (test_grip_slip). impratio:
    # with the default 1 a pile of peaches still creeps after 8 s (test_sim_world's settling);
    # with 5 it settles, and the grip's slip threshold stays within the 20 %.
    ET.SubElement(
        root,
        "option",
        timestep=attr([timestep]),
        integrator="implicitfast",
        cone="elliptic",
        impratio=str(IMPRATIO),
        noslip_iterations=str(NOSLIP_ITERATIONS),
    )
    visual = ET.SubElement(root, "visual")
    ET.SubElement(visual, "global", offwidth=str(cam["width"]), offheight=str(cam["height"]))
    ET.SubElement(visual, "quality", shadowsize="0", offsamples="0")
    light = scene.light
    ET.SubElement(visual, "headlight", ambient=attr([light.ambient] * 3), diffuse=attr([0.25] * 3), specular="0 0 0")
    ET.SubElement(visual, "map", znear="0.005", zfar="20")
    ET.SubElement(root, "asset")
    assets: dict[str, bytes] = {}
    worldbody = ET.SubElement(root, "worldbody")
    ET.SubElement(
        worldbody,
        "light",
        name="sun",
        directional="true",
        castshadow="false",
        dir=attr(light.direction),
        diffuse=attr([light.diffuse] * 3),
        specular="0.1 0.1 0.1",
    )
    _workcell(root, worldbody, assets, cell)
    if calibration_board:
        _calibration_board(root, worldbody, assets)

    if robot == "arm":
        robot_bodies(worldbody, paths.URDF_PATH.read_text())
        link8 = find_body(worldbody, "panda_link8")
        offset = np.eye(4) if true_mount_offset is None else np.asarray(true_mount_offset, float)
        if cell is not None:
            offset = offset @ cell.camera_mount
        T_mount = camera_mount_matrix(offset)
        cam_body = ET.SubElement(
            link8, "body", name="camera_link", pos=attr(T_mount[:3, 3]), quat=attr(mat_to_quat(T_mount[:3, :3]))
        )
        ET.SubElement(cam_body, "site", name="camera_link", size="0.005", rgba="0 0 1 0.5", group="3")
        _camera(cam_body, "wrist", [0, 0, 0], R_LINK_TO_OPTICAL, cam["fovy_deg"])
    else:
        free_hand_bodies(root, worldbody, paths.URDF_PATH.read_text())
    hand_tcp = find_body(worldbody, "panda_hand_tcp")
    ET.SubElement(hand_tcp, "site", name="tcp", size="0.004", rgba="1 0 0 0.5", group="3")

    for name in wc["views"]:
        T = view_pose(name)
        _camera(worldbody, f"{name}_view", T[:3, 3], T[:3, :3], cam["fovy_deg"])
    _inspection_station(worldbody, wc, cam["fovy_deg"])

    for f in scene.fruits:
        fruit_body(root, worldbody, f, cell)

    actuator = ET.SubElement(root, "actuator")
    for i, name in enumerate(load_robot_params().joint_names if robot == "arm" else []):
        # Stiff velocity tracking, like the Panda's joint velocity interface. No force clamp here:
        # implicitfast treats the actuator's damping implicitly only while it is unclamped, and
        # a clamped stiff servo chatters between its limits (a joint-level actuatorfrcrange
        # with actuatorgravcomp ran joint 7 away at its limit). The sim runner limits the
        # torque through the command instead (franka_safety.torque_limited_command).
        kv = 2000.0 if i < 4 else 600.0
        ET.SubElement(actuator, "velocity", name=f"{name}_velocity", joint=name, kv=attr([kv]))
    # Fingers: a position servo on the half-opening, force-limited at run time, and a force
    # motor that holds a grasp (GripperModel explains the factor 2).
    g = load_gripper_params()
    ET.SubElement(
        actuator,
        "position",
        name="gripper",
        joint="panda_finger_joint1",
        kp="2000",
        kv="20",
        forcerange=attr([-2 * g.finger_force_max, 2 * g.finger_force_max]),
        ctrlrange=attr([0.0, g.max_opening / 2]),
    )
    ET.SubElement(
        actuator,
        "motor",
        name="gripper_force",
        joint="panda_finger_joint1",
        ctrlrange=attr([-2 * g.finger_force_max, 0.0]),
    )
    equality = root.find("equality")
    if equality is None:
        equality = ET.SubElement(root, "equality")
    ET.SubElement(
        equality,
        "joint",
        joint1="panda_finger_joint2",
        joint2="panda_finger_joint1",
        polycoef="0 1 0 0 0",
        solref="0.002 1",
    )
    contact = ET.SubElement(root, "contact")
    ET.SubElement(contact, "exclude", body1="panda_leftfinger", body2="panda_rightfinger")
    fruit_pad_pairs(contact, worldbody, scene)
    ET.indent(root)
    return ET.tostring(root, encoding="unicode"), assets
