"""The Panda in MJCF, converted from the URDF (the one robot description): the arm's bodies,
joints, geoms and inertias, and the hand alone for free-floating grasp trials."""

from __future__ import annotations

import xml.etree.ElementTree as ET

import numpy as np

from fruitpack.robot.transforms import mat_to_quat, rpy_to_mat

# Contact groups: the arm's geoms touch the world and fruit but not each other.
ARM_CONTYPE, ARM_CONAFFINITY = 2, 1
WORLD_CONTYPE, WORLD_CONAFFINITY = 1, 3
# The finger pads' contact: softer than the fruit's own, so a grip presses a patch, not a point.
PAD_SOLREF, PAD_SOLIMP = "0.008 1", "0.8 0.95 0.004"
PAD_GEOMS = ("panda_leftfinger/pad", "panda_rightfinger/pad")


def attr(values) -> str:
    return " ".join(f"{float(v):.10g}" for v in np.atleast_1d(values))


def _origin(el: ET.Element | None) -> tuple[np.ndarray, np.ndarray]:
    if el is None:
        return np.zeros(3), np.eye(3)
    xyz = np.array([float(v) for v in el.get("xyz", "0 0 0").split()])
    rpy = [float(v) for v in el.get("rpy", "0 0 0").split()]
    return xyz, rpy_to_mat(rpy)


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
            "pos": attr(pos),
            "quat": attr(mat_to_quat(R)),
            "contype": str(ARM_CONTYPE),
            "conaffinity": str(ARM_CONAFFINITY),
            "group": "1",
        }
        if g.tag == "cylinder":
            attrs.update(type="cylinder", size=attr([float(g.get("radius")), float(g.get("length")) / 2]))
        elif g.tag == "sphere":
            attrs.update(type="sphere", size=attr([float(g.get("radius"))]))
        elif g.tag == "box":
            attrs.update(type="box", size=attr(np.array([float(v) for v in g.get("size").split()]) / 2))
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
    body = ET.SubElement(parent, "body", name=link_name, pos=attr(pos), quat=attr(mat_to_quat(R)))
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
            pos=attr(ipos),
            mass=inertial.find("mass").get("value"),
            diaginertia=attr([float(inertia.get(k)) for k in ("ixx", "iyy", "izz")]),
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


def find_body(el: ET.Element, name: str) -> ET.Element:
    for b in el.iter("body"):
        if b.get("name") == name:
            return b
    raise KeyError(name)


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
    quat = attr(mat_to_quat(np.diag([1.0, -1.0, -1.0])))
    ET.SubElement(worldbody, "body", name="hand_target", mocap="true", pos=attr(FREE_HAND_PARK), quat=quat)
    hand = _urdf_body(worldbody, urdf, "panda_hand", None, children, links, True)
    hand.set("pos", attr(FREE_HAND_PARK))
    hand.set("quat", quat)
    ET.SubElement(hand, "freejoint", name="hand_free")
    hand.insert(0, hand[-1])  # joints come first in a body
    hand.remove(hand[-1])
    equality = root.find("equality")
    if equality is None:
        equality = ET.SubElement(root, "equality")
    ET.SubElement(equality, "weld", body1="hand_target", body2="panda_hand", solref="0.01 1")
    return hand
