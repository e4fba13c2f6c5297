"""Skin defects of the field profile's fruit (issue 33): bruises, rot spots and scars drawn per
fruit from realism.yaml's `defects` (their shares, counts, sizes and colours, each with its
source), on a random side, from a random stream of their own (sim.realism.field_rng), so the
rest of a field scene is what it was without them.

A defect is drawn as a spherical cap on the skin: a sphere, visual only, whose part outside the
fruit is a patch of the defect's diameter standing `CAP_HEIGHT` proud at its middle and meeting
the skin at its edge, so it follows the fruit's curvature as a flat decal would not."""

from __future__ import annotations

import numpy as np

from fruitpack.grading import Defect

CAP_HEIGHT = 0.0004  # m: proud of the skin at the patch's middle (under the depth noise)


def draw_defects(cfg: dict | None, skin_rgb, rng: np.random.Generator) -> tuple[list[Defect], list[list[float]]]:
    """(defects, rgb of each) for one fruit; cfg: realism.yaml defects entry of the kind (None:
    the kind has no defects drawn)."""
    if not cfg:
        return [], []
    defects, colours = [], []
    for kind in sorted(cfg):  # a fixed order: the draws do not depend on the YAML's
        c = cfg[kind]
        if rng.random() >= c["share"]:
            continue
        n = int(rng.integers(c["count"][0], c["count"][1] + 1))
        for _ in range(n):
            d = rng.normal(size=3)
            d /= np.linalg.norm(d)
            diameter = float(rng.uniform(*c["diameter"]))
            defects.append(Defect(kind, tuple(float(v) for v in d), diameter))
            colours.append(defect_colour(c, skin_rgb))
    return defects, colours


def defect_colour(c: dict, skin_rgb) -> list[float]:
    """The patch's colour: the kind's colour, blended with the skin's by `skin_share`."""
    s = float(c.get("skin_share", 0.0))
    rgb = (1.0 - s) * np.asarray(c["colour"], float) + s * np.asarray(skin_rgb, float)
    return [float(v) for v in np.clip(rgb, 0.0, 1.0)]


def surface_distance(direction, half_axes=None, vertices=None) -> float:
    """Distance from the fruit's centre to its skin along a body-frame unit direction: the
    ellipsoid's (half_axes) or the convex hull's of a mesh's vertices."""
    d = np.asarray(direction, float)
    if vertices is None:
        return float(1.0 / np.sqrt(np.sum((d / np.asarray(half_axes, float)) ** 2)))
    from scipy.spatial import ConvexHull

    eq = ConvexHull(np.asarray(vertices, float)).equations  # n . x + e <= 0 inside
    facing = eq[:, :3] @ d
    ahead = facing > 1e-12
    return float(np.min(-eq[ahead, 3] / facing[ahead]))


def cap_sphere(skin_distance: float, diameter: float, height: float = CAP_HEIGHT) -> tuple[float, float]:
    """(radius, centre distance from the fruit's centre along the defect's direction) of the
    sphere whose cap outside a fruit of local radius skin_distance is a patch of the diameter,
    standing `height` proud at its middle (the law of cosines at the patch's edge)."""
    s = float(skin_distance)
    theta = diameter / (2.0 * s)  # the patch's angular radius
    k = s + height  # the cap's top
    rho = (k * k + s * s - 2.0 * s * k * np.cos(theta)) / (2.0 * (k - s * np.cos(theta)))
    return float(rho), float(k - rho)
