"""MJCF of the whole workcell: the Panda converted from the URDF (the one robot description),
the wrist camera at its true mount, table, crate, tray with ArUco markers, lights and fruit."""

from __future__ import annotations

import xml.etree.ElementTree as ET

import cv2
import numpy as np

from fruitpack import paths
from fruitpack.robot.params import R_LINK_TO_OPTICAL, camera_mount_matrix, load_gripper_params, load_robot_params
from fruitpack.robot.transforms import mat_to_quat, rot_x, rot_y, rpy_to_mat
from fruitpack.sim.scene import FruitSpec, SceneSpec
from fruitpack.workcell import load_fruit_catalogue, load_workcell, static_boxes, tray, view_pose

# Contact groups: the arm's geoms touch the world and fruit but not each other.
ARM_CONTYPE, ARM_CONAFFINITY = 2, 1
WORLD_CONTYPE, WORLD_CONAFFINITY = 1, 3

# The finger pads' contact: softer than the fruit's own, so a grip presses a patch, not a point.
PAD_SOLREF, PAD_SOLIMP = "0.008 1", "0.8 0.95 0.004"
PAD_GEOMS = ("panda_leftfinger/pad", "panda_rightfinger/pad")
NOSLIP_ITERATIONS, IMPRATIO = 10, 5

# A MuJoCo camera looks along its -z with +y up: optical frame turned by pi about x.
R_OPTICAL_TO_MJCAM = rot_x(np.pi)


def _f(values) -> str:
    return " ".join(f"{float(v):.10g}" for v in np.atleast_1d(values))


def _origin(el: ET.Element | None) -> tuple[np.ndarray, np.ndarray]:
    if el is None:
        return np.zeros(3), np.eye(3)
    xyz = np.array([float(v) for v in el.get("xyz", "0 0 0").split()])
    rpy = [float(v) for v in el.get("rpy", "0 0 0").split()]
    return xyz, rpy_to_mat(rpy)


# --------------------------------------------------------------------------- robot from URDF


_LINK_RGBA = {
    "finger": "0.2 0.2 0.2 1",
    "pad": "0.9 0.45 0.1 1",
    "camera_housing": "0.15 0.15 0.15 1",
    "hand_body": "0.85 0.85 0.85 1",
}


def _urdf_geoms(body: ET.Element, link: ET.Element):
    for col in link.findall("collision"):
        name = col.get("name", "geom")
        pos, R = _origin(col.find("origin"))
        g = col.find("geometry")[0]
        attrs = {
            "name": f"{link.get('name')}/{name}",
            "pos": _f(pos),
            "quat": _f(mat_to_quat(R)),
            "contype": str(ARM_CONTYPE),
            "conaffinity": str(ARM_CONAFFINITY),
            "group": "1",
        }
        if g.tag == "cylinder":
            attrs.update(type="cylinder", size=_f([float(g.get("radius")), float(g.get("length")) / 2]))
        elif g.tag == "sphere":
            attrs.update(type="sphere", size=_f([float(g.get("radius"))]))
        elif g.tag == "box":
            attrs.update(type="box", size=_f(np.array([float(v) for v in g.get("size").split()]) / 2))
        else:
            raise ValueError(f"URDF geometry '{g.tag}' is not a primitive")
        attrs["rgba"] = _LINK_RGBA.get(name, "0.92 0.92 0.92 1" if "capsule" in name else "0.5 0.5 0.5 1")
        if name == "pad":
            # Compliant pads: a softer, slightly wider contact (soft fingers). Against fruit the
            # explicit pairs of fruit_pad_pairs() decide; these values meet everything else.
            attrs.update(solref=PAD_SOLREF, solimp=PAD_SOLIMP, condim="4")
        ET.SubElement(body, "geom", attrs)


def _urdf_body(
    parent: ET.Element,
    urdf: ET.Element,
    link_name: str,
    joint: ET.Element | None,
    children: dict[str, list[ET.Element]],
    links: dict[str, ET.Element],
    gravcomp: bool,
):
    pos, R = _origin(joint.find("origin") if joint is not None else None)
    body = ET.SubElement(parent, "body", name=link_name, pos=_f(pos), quat=_f(mat_to_quat(R)))
    if gravcomp:
        body.set("gravcomp", "1")
    link = links[link_name]
    inertial = link.find("inertial")
    if inertial is not None:
        ipos, _ = _origin(inertial.find("origin"))
        inertia = inertial.find("inertia")
        ET.SubElement(
            body,
            "inertial",
            pos=_f(ipos),
            mass=inertial.find("mass").get("value"),
            diaginertia=_f([float(inertia.get(k)) for k in ("ixx", "iyy", "izz")]),
        )
    if joint is not None and joint.get("type") in ("revolute", "prismatic"):
        lim = joint.find("limit")
        attrs = {
            "name": joint.get("name"),
            "type": "hinge" if joint.get("type") == "revolute" else "slide",
            "axis": joint.find("axis").get("xyz"),
            "range": f"{lim.get('lower')} {lim.get('upper')}",
            "limited": "true",
        }
        if joint.get("type") == "revolute":
            attrs.update(armature="0.1", damping="0.0")
        else:
            attrs.update(armature="0.01", damping="2.0")
        ET.SubElement(body, "joint", attrs)
    _urdf_geoms(body, link)
    for child_joint in children.get(link_name, []):
        _urdf_body(body, urdf, child_joint.find("child").get("link"), child_joint, children, links, gravcomp)
    return body


def robot_bodies(worldbody: ET.Element, urdf_text: str) -> ET.Element:
    urdf = ET.fromstring(urdf_text)
    links = {link.get("name"): link for link in urdf.findall("link")}
    children: dict[str, list[ET.Element]] = {}
    for j in urdf.findall("joint"):
        children.setdefault(j.find("parent").get("link"), []).append(j)
    root_joint = children["world"][0]
    return _urdf_body(worldbody, urdf, root_joint.find("child").get("link"), root_joint, children, links, True)


def _find_body(el: ET.Element, name: str) -> ET.Element:
    for b in el.iter("body"):
        if b.get("name") == name:
            return b
    raise KeyError(name)


# --------------------------------------------------------------------------- workcell


def _box(parent, name, center, size, rgba, **extra):
    # Rigid furniture: a stiffer contact than the fruit's, taking precedence, so fruit wedged
    # against a wall by the pile does not sink into it.
    attrs = {
        "name": name,
        "type": "box",
        "pos": _f(center),
        "size": _f(np.asarray(size) / 2),
        "rgba": _f(rgba),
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
        pos=_f([0.0, 0.0, -float(wc["floor_depth"])]),
        contype=str(WORLD_CONTYPE),
        conaffinity=str(WORLD_CONAFFINITY),
    )

    col = wc["crate"]["colour"] + [1]
    T_crate = np.eye(4) if cell is None else cell.crate_transform()
    for name, pose, half in static_boxes():
        if name.startswith("crate/"):
            true_pose = T_crate @ pose
            _box(worldbody, name, true_pose[:3, 3], 2 * half, col, quat=_f(mat_to_quat(true_pose[:3, :3])))

    tr = tray() if cell is None else cell.true_tray()
    tcol = wc["tray"]["colour"] + [1]
    body = ET.SubElement(
        worldbody, "body", name="tray", pos=_f([*tr.center_xy, 0.0]), quat=_f(mat_to_quat(tr.rotation()))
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
            pos=_f([cc[0], cc[1], top + 0.0005]),
            size=_f([tr.marker_size / 2, tr.marker_size / 2, 0.01]),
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
        pos=_f(T[:3, 3]),
        size=_f([*(board.size / 2), 0.01]),
        contype="0",
        conaffinity="0",
        group="2",
    )


def _camera(parent: ET.Element, name: str, pos, R_optical: np.ndarray, fovy: float):
    ET.SubElement(
        parent, "camera", name=name, pos=_f(pos), quat=_f(mat_to_quat(R_optical @ R_OPTICAL_TO_MJCAM)), fovy=_f([fovy])
    )


# --------------------------------------------------------------------------- fruit


def _field_fruit_geoms(root: ET.Element, body: ET.Element, f: FruitSpec, common: dict, rgba: str):
    """The field profile's irregular fruit: convex meshes (sim.fruit_shapes) in place of the
    nominal primitives, with the same geom names (the pads' pairs and the damage find them so)."""
    from fruitpack.sim.fruit_shapes import banana_pieces, round_fruit_vertices

    asset = root.find("asset")
    if f.kind == "banana":
        length, width, curvature = f.size
        cat = load_fruit_catalogue()["banana"]
        pieces = banana_pieces(
            length, width, f.shape["thickness"], curvature, int(cat["segments"]), f.shape["ridges"], f.shape["phase"]
        )
        for i, v in enumerate(pieces):
            ET.SubElement(asset, "mesh", name=f"fruit{f.id}_seg{i}", vertex=_f(v.ravel()))
            ET.SubElement(
                body,
                "geom",
                dict(
                    common,
                    name=f"fruit{f.id}/seg{i}",
                    type="mesh",
                    mesh=f"fruit{f.id}_seg{i}",
                    rgba=rgba,
                    mass=_f([f.mass / len(pieces)]),
                ),
            )
        return
    s = f.shape
    v = round_fruit_vertices(
        f.size, s["lobes_k"], s["lobe_amplitude"], s["lobe_phase"], s["flat_poles"], s["pointed_poles"]
    )
    ET.SubElement(asset, "mesh", name=f"fruit{f.id}_body", vertex=_f(v.ravel()))
    ET.SubElement(
        body,
        "geom",
        dict(common, name=f"fruit{f.id}/body", type="mesh", mesh=f"fruit{f.id}_body", rgba=rgba, mass=_f([f.mass])),
    )


def _fruit_body(root: ET.Element, worldbody: ET.Element, f: FruitSpec, cell=None):
    pos, quat = (f.drop_pos, f.drop_quat) if cell is None else cell.true_drop(f.drop_pos, f.drop_quat)
    body = ET.SubElement(worldbody, "body", name=f"fruit{f.id}", pos=_f(pos), quat=_f(quat))
    # A little angular damping stands for the fruit's material losses: without it a lone
    # ellipsoid rocks on the floor for many seconds.
    ET.SubElement(body, "joint", type="free", name=f"fruit{f.id}", damping="2e-4")
    rgba = _f(list(f.colour) + [1.0])
    common = {
        "contype": str(WORLD_CONTYPE),
        "conaffinity": str(WORLD_CONAFFINITY),
        "condim": "6",
        "friction": _f([f.friction, 0.01, 0.004]),
        "solref": "0.004 1",
        "solimp": "0.95 0.99 0.001",
        "group": "0",
    }
    if f.shape:
        _field_fruit_geoms(root, body, f, common, rgba)
    elif f.kind == "banana":
        length, diameter, curvature = f.size
        n = int(load_fruit_catalogue()["banana"]["segments"])
        radius = 1.0 / curvature
        angle = length / radius
        seg_len = length / n
        for i in range(n):
            a = -angle / 2 + (i + 0.5) * angle / n
            p = np.array([radius * np.sin(a), 0.0, radius * (1 - np.cos(a))])
            tangent_rot = rot_y(np.pi / 2 - a)  # capsule z along the arc tangent (cos a, 0, sin a)
            taper = 1.0 - 0.35 * abs(2 * (i + 0.5) / n - 1) ** 2
            ET.SubElement(
                body,
                "geom",
                dict(
                    common,
                    name=f"fruit{f.id}/seg{i}",
                    type="capsule",
                    pos=_f(p),
                    quat=_f(mat_to_quat(tangent_rot)),
                    size=_f([diameter / 2 * taper, seg_len / 2]),
                    rgba=rgba,
                    mass=_f([f.mass / n]),
                ),
            )
    else:
        ET.SubElement(
            body,
            "geom",
            dict(common, name=f"fruit{f.id}/body", type="ellipsoid", size=_f(f.size), rgba=rgba, mass=_f([f.mass])),
        )
    if f.kind == "banana":
        _banana_stem(body, f, common)


def _banana_stem(body: ET.Element, f: FruitSpec, common: dict):
    length, _, curvature = f.size
    stem = load_fruit_catalogue()["banana"]["stem"]
    radius = 1.0 / curvature
    a = length / radius / 2
    tip = np.array([radius * np.sin(a), 0.0, radius * (1 - np.cos(a))])
    tangent = np.array([np.cos(a), 0.0, np.sin(a)])
    sp = tip + tangent * (stem["length"] / 2 + 0.004)
    ET.SubElement(
        body,
        "geom",
        dict(
            common,
            name=f"fruit{f.id}/stem",
            type="capsule",
            pos=_f(sp),
            quat=_f(mat_to_quat(rot_y(np.pi / 2 - a))),
            size=_f([stem["diameter"] / 2, stem["length"] / 2]),
            rgba=_f(stem["colour"] + [1]),
            mass="0.002",
        ),
    )


def fruit_pad_pairs(contact: ET.Element, worldbody: ET.Element, scene: SceneSpec):
    """Every fruit geom against both finger pads as an explicit pair, with the coefficients of
    fruit skin on the pad (fruit.yaml pad_friction, with its source): an explicit pair replaces
    MuJoCo's dynamic contact of those two geoms, so no priority or maximum rule makes the grip
    stickier than the skin is. Torsion: a uniformly pressed circular patch of radius a resists
    a twist about its normal up to (2/3) mu a N (fruit.yaml pad_patch_radius)."""
    fruit_geoms = {}
    for g in worldbody.iter("geom"):
        name = g.get("name", "")
        if name.startswith("fruit") and "/" in name:
            fruit_geoms.setdefault(int(name[5 : name.index("/")]), []).append(name)
    cat = load_fruit_catalogue()
    for f in scene.fruits:
        mu = f.pad_friction
        torsion = 2.0 / 3.0 * mu * float(cat[f.kind]["pad_patch_radius"])
        for geom in fruit_geoms.get(f.id, []):
            for pad in PAD_GEOMS:
                ET.SubElement(
                    contact,
                    "pair",
                    geom1=geom,
                    geom2=pad,
                    condim="4",
                    friction=_f([mu, mu, torsion, 1e-4, 1e-4]),
                    solref=PAD_SOLREF,
                    solimp=PAD_SOLIMP,
                )


# --------------------------------------------------------------------------- assembly


FREE_HAND_PARK = (0.45, 0.0, 0.8)  # where the free-floating hand waits, out of the cameras' way


def free_hand_bodies(root: ET.Element, worldbody: ET.Element, urdf_text: str) -> ET.Element:
    """The hand (with camera housing, soft fingers and panda_hand_tcp) alone: the free-floating
    hand of grasp trials (the VGN protocol). A free body, gravity-compensated, welded to the mocap
    body `hand_target` that the trial moves: a mocap body itself has no velocity, so pads on it
    would hold a fruit back by friction instead of carrying it."""
    urdf = ET.fromstring(urdf_text)
    links = {link.get("name"): link for link in urdf.findall("link")}
    children: dict[str, list[ET.Element]] = {}
    for j in urdf.findall("joint"):
        children.setdefault(j.find("parent").get("link"), []).append(j)
    quat = _f(mat_to_quat(np.diag([1.0, -1.0, -1.0])))
    ET.SubElement(worldbody, "body", name="hand_target", mocap="true", pos=_f(FREE_HAND_PARK), quat=quat)
    hand = _urdf_body(worldbody, urdf, "panda_hand", None, children, links, True)
    hand.set("pos", _f(FREE_HAND_PARK))
    hand.set("quat", quat)
    ET.SubElement(hand, "freejoint", name="hand_free")
    hand.insert(0, hand[-1])  # joints come first in a body
    hand.remove(hand[-1])
    equality = root.find("equality")
    if equality is None:
        equality = ET.SubElement(root, "equality")
    ET.SubElement(equality, "weld", body1="hand_target", body2="panda_hand", solref="0.01 1")
    return hand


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
        timestep=_f([timestep]),
        integrator="implicitfast",
        cone="elliptic",
        impratio=str(IMPRATIO),
        noslip_iterations=str(NOSLIP_ITERATIONS),
    )
    visual = ET.SubElement(root, "visual")
    ET.SubElement(visual, "global", offwidth=str(cam["width"]), offheight=str(cam["height"]))
    ET.SubElement(visual, "quality", shadowsize="0", offsamples="0")
    light = scene.light
    ET.SubElement(visual, "headlight", ambient=_f([light.ambient] * 3), diffuse=_f([0.25] * 3), specular="0 0 0")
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
        dir=_f(light.direction),
        diffuse=_f([light.diffuse] * 3),
        specular="0.1 0.1 0.1",
    )
    _workcell(root, worldbody, assets, cell)
    if calibration_board:
        _calibration_board(root, worldbody, assets)

    if robot == "arm":
        robot_bodies(worldbody, paths.URDF_PATH.read_text())
        link8 = _find_body(worldbody, "panda_link8")
        offset = np.eye(4) if true_mount_offset is None else np.asarray(true_mount_offset, float)
        if cell is not None:
            offset = offset @ cell.camera_mount
        T_mount = camera_mount_matrix(offset)
        cam_body = ET.SubElement(
            link8, "body", name="camera_link", pos=_f(T_mount[:3, 3]), quat=_f(mat_to_quat(T_mount[:3, :3]))
        )
        ET.SubElement(cam_body, "site", name="camera_link", size="0.005", rgba="0 0 1 0.5", group="3")
        _camera(cam_body, "wrist", [0, 0, 0], R_LINK_TO_OPTICAL, cam["fovy_deg"])
    else:
        free_hand_bodies(root, worldbody, paths.URDF_PATH.read_text())
    hand_tcp = _find_body(worldbody, "panda_hand_tcp")
    ET.SubElement(hand_tcp, "site", name="tcp", size="0.004", rgba="1 0 0 0.5", group="3")

    for name in wc["views"]:
        T = view_pose(name)
        _camera(worldbody, f"{name}_view", T[:3, 3], T[:3, :3], cam["fovy_deg"])

    for f in scene.fruits:
        _fruit_body(root, worldbody, f, cell)

    actuator = ET.SubElement(root, "actuator")
    for i, name in enumerate(load_robot_params().joint_names if robot == "arm" else []):
        # Stiff velocity tracking, like the Panda's joint velocity interface. No force clamp here:
        # implicitfast treats the actuator's damping implicitly only while it is unclamped, and
        # a clamped stiff servo chatters between its limits (a joint-level actuatorfrcrange
        # with actuatorgravcomp ran joint 7 away at its limit). The sim runner limits the
        # torque through the command instead (franka_safety.torque_limited_command).
        kv = 2000.0 if i < 4 else 600.0
        ET.SubElement(actuator, "velocity", name=f"{name}_velocity", joint=name, kv=_f([kv]))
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
        forcerange=_f([-2 * g.finger_force_max, 2 * g.finger_force_max]),
        ctrlrange=_f([0.0, g.max_opening / 2]),
    )
    ET.SubElement(
        actuator,
        "motor",
        name="gripper_force",
        joint="panda_finger_joint1",
        ctrlrange=_f([-2 * g.finger_force_max, 0.0]),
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
