"""The fruit in MJCF: one body per fruit of a scene (the kind's primitive, or the field
realism's drawn shape), the banana's stem, and the fruit-pad contact pairs of the grip."""

from __future__ import annotations

import xml.etree.ElementTree as ET

import numpy as np

from fruitpack.robot.transforms import mat_to_quat, rot_y
from fruitpack.sim.defects import patch_vertices
from fruitpack.sim.mjcf_robot import PAD_GEOMS, PAD_SOLIMP, PAD_SOLREF, WORLD_CONAFFINITY, WORLD_CONTYPE, attr
from fruitpack.sim.scene import FruitSpec, SceneSpec
from fruitpack.workcell import load_fruit_catalogue


def _field_fruit_geoms(root: ET.Element, body: ET.Element, f: FruitSpec, common: dict, rgba: str):
    """The field profile's irregular fruit: convex meshes (sim.fruit_shapes) in place of the
    nominal primitives, with the same geom names (the pads' pairs and the damage find them so)."""
    from fruitpack.sim.fruit_shapes import banana_pieces

    asset = root.find("asset")
    if f.kind == "banana":
        length, width, curvature = f.size
        cat = load_fruit_catalogue()["banana"]
        pieces = banana_pieces(
            length, width, f.shape["thickness"], curvature, int(cat["segments"]), f.shape["ridges"], f.shape["phase"]
        )
        for i, v in enumerate(pieces):
            ET.SubElement(asset, "mesh", name=f"fruit{f.id}_seg{i}", vertex=attr(v.ravel()))
            ET.SubElement(
                body,
                "geom",
                dict(
                    common,
                    name=f"fruit{f.id}/seg{i}",
                    type="mesh",
                    mesh=f"fruit{f.id}_seg{i}",
                    rgba=rgba,
                    mass=attr([f.mass / len(pieces)]),
                ),
            )
        return
    v = field_vertices(f)
    ET.SubElement(asset, "mesh", name=f"fruit{f.id}_body", vertex=attr(v.ravel()))
    ET.SubElement(
        body,
        "geom",
        dict(common, name=f"fruit{f.id}/body", type="mesh", mesh=f"fruit{f.id}_body", rgba=rgba, mass=attr([f.mass])),
    )


def field_vertices(f: FruitSpec) -> np.ndarray:
    """The field profile's round fruit's mesh vertices, body frame (sim.fruit_shapes)."""
    from fruitpack.sim.fruit_shapes import round_fruit_vertices

    s = f.shape
    return round_fruit_vertices(
        f.size, s["lobes_k"], s["lobe_amplitude"], s["lobe_phase"], s["flat_poles"], s["pointed_poles"]
    )


def _defect_geoms(root: ET.Element, body: ET.Element, f: FruitSpec):
    """Each skin defect as a visual-only patch on the skin (sim.defects): no contact, no mass,
    and named without the fruit's "/" so no pad pair or damage count takes it."""
    if f.kind == "banana":
        raise ValueError("skin defects are drawn on round fruit only")
    vertices = field_vertices(f) if f.shape else None
    asset = root.find("asset")
    for k, d in enumerate(f.defects):
        v = patch_vertices(d["direction"], float(d["diameter"]), half_axes=f.size, vertices=vertices)
        ET.SubElement(asset, "mesh", name=f"fruit{f.id}_defect{k}", vertex=attr(v.ravel()))
        ET.SubElement(
            body,
            "geom",
            name=f"fruit{f.id}_defect{k}",
            type="mesh",
            mesh=f"fruit{f.id}_defect{k}",
            rgba=attr(list(d["rgb"]) + [1.0]),
            contype="0",
            conaffinity="0",
            density="0",
            group="0",
        )


def fruit_body(root: ET.Element, worldbody: ET.Element, f: FruitSpec, cell=None):
    pos, quat = (f.drop_pos, f.drop_quat) if cell is None or f.at_rest else cell.true_drop(f.drop_pos, f.drop_quat)
    body = ET.SubElement(worldbody, "body", name=f"fruit{f.id}", pos=attr(pos), quat=attr(quat))
    # A little angular damping stands for the fruit's material losses: without it a lone
    # ellipsoid rocks on the floor for many seconds.
    ET.SubElement(body, "joint", type="free", name=f"fruit{f.id}", damping="2e-4")
    rgba = attr(list(f.colour) + [1.0])
    common = {
        "contype": str(WORLD_CONTYPE),
        "conaffinity": str(WORLD_CONAFFINITY),
        "condim": "6",
        "friction": attr([f.friction, 0.01, 0.004]),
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
                    pos=attr(p),
                    quat=attr(mat_to_quat(tangent_rot)),
                    size=attr([diameter / 2 * taper, seg_len / 2]),
                    rgba=rgba,
                    mass=attr([f.mass / n]),
                ),
            )
    else:
        ET.SubElement(
            body,
            "geom",
            dict(common, name=f"fruit{f.id}/body", type="ellipsoid", size=attr(f.size), rgba=rgba, mass=attr([f.mass])),
        )
    if f.kind == "banana":
        _banana_stem(body, f, common)
    if f.defects:
        _defect_geoms(root, body, f)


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
            pos=attr(sp),
            quat=attr(mat_to_quat(rot_y(np.pi / 2 - a))),
            size=attr([stem["diameter"] / 2, stem["length"] / 2]),
            rgba=attr(stem["colour"] + [1]),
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
                    friction=attr([mu, mu, torsion, 1e-4, 1e-4]),
                    solref=PAD_SOLREF,
                    solimp=PAD_SOLIMP,
                )
