"""Skin defects of the field profile's fruit (issue 33): bruises, rot spots and scars drawn per
fruit from realism.yaml's `defects` (their shares, counts, sizes and colours, each with its
source), on a random side, from a random stream of their own (sim.realism.field_rng), so the
rest of a field scene is what it was without them.

A defect is drawn as a thin convex patch on the skin, visual only: the skin within the defect's
diameter lifted by `CAP_HEIGHT`, so it follows the fruit's own surface (its lobes and flattened
poles) as a flat decal or a sphere would not."""

from __future__ import annotations

import numpy as np

from fruitpack.grading import Defect

CAP_HEIGHT = 0.0004  # m: proud of the skin (under the depth noise)
PATCH_DEPTH = 0.001  # m: how far the patch reaches under the skin (hidden: gives it volume)
PATCH_SPACING = 0.003  # m between the patch's points: a chord over 3 mm of a 3 cm fruit sags 0.04 mm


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


def surface_distance(directions, half_axes=None, vertices=None) -> np.ndarray:
    """Distance from the fruit's centre to its skin along body-frame unit directions ((N, 3) or
    (3,)): the ellipsoid's (half_axes) or the convex hull's of a mesh's vertices."""
    return _distance(directions, half_axes, None if vertices is None else _hull_equations(vertices))


def _hull_equations(vertices) -> np.ndarray:
    from scipy.spatial import ConvexHull

    return ConvexHull(np.asarray(vertices, float)).equations  # n . x + e <= 0 inside


def _distance(directions, half_axes, equations) -> np.ndarray:
    u = np.atleast_2d(np.asarray(directions, float))
    if equations is None:
        return 1.0 / np.sqrt(np.sum((u / np.asarray(half_axes, float)) ** 2, axis=1))
    facing = u @ equations[:, :3].T
    with np.errstate(divide="ignore"):
        reach = np.where(facing > 1e-12, -equations[:, 3] / facing, np.inf)
    return reach.min(axis=1)


def patch_directions(direction, angular_radius: float, spacing: float) -> np.ndarray:
    """Unit directions covering a cap of the angular radius about `direction`, `spacing` (rad)
    apart: rings about the centre, the last on the cap's edge."""
    d = np.asarray(direction, float)
    e1 = np.cross(d, [1.0, 0.0, 0.0] if abs(d[0]) < 0.9 else [0.0, 1.0, 0.0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(d, e1)
    rings = max(2, int(np.ceil(angular_radius / spacing)))
    out = [d]
    for j in range(1, rings + 1):
        a = angular_radius * j / rings
        m = max(6, int(np.ceil(2 * np.pi * np.sin(a) / spacing)))
        phi = np.linspace(0.0, 2 * np.pi, m, endpoint=False)
        ring = np.cos(a) * d + np.sin(a) * (np.outer(np.cos(phi), e1) + np.outer(np.sin(phi), e2))
        out.extend(ring)
    return np.array(out)


def patch_vertices(direction, diameter: float, half_axes=None, vertices=None) -> np.ndarray:
    """(N, 3) body-frame vertices of a defect's patch: the skin within the patch lifted by
    CAP_HEIGHT, and the same points PATCH_DEPTH under it. Their convex hull (as MuJoCo takes a
    mesh given by its vertices) lies on the skin: the skin is convex, and the points are close
    enough (PATCH_SPACING) that no chord between them sags by CAP_HEIGHT."""
    eq = None if vertices is None else _hull_equations(vertices)  # once for the patch's every point
    centre = float(_distance(direction, half_axes, eq)[0])
    u = patch_directions(direction, diameter / (2.0 * centre), PATCH_SPACING / centre)
    s = _distance(u, half_axes, eq)[:, None]
    return np.vstack([(s + CAP_HEIGHT) * u, (s - PATCH_DEPTH) * u])


def graded_truth(fruit, quat_wxyz) -> dict | None:
    """The sim's truth of a fruit of a graded kind (a scene.FruitSpec at orientation quat_wxyz):
    its grade under grading.yaml and whether it lies best side up; None for a kind not graded."""
    from fruitpack.grading import load_standard
    from fruitpack.grading.standard import graded_kinds
    from fruitpack.robot.transforms import quaternion_to_matrix

    if fruit.kind not in graded_kinds():
        return None
    standard = load_standard(fruit.kind)
    defects = fruit.skin_defects()
    w, x, y, z = quat_wxyz
    up_in_body = quaternion_to_matrix([x, y, z, w]).T @ [0.0, 0.0, 1.0]
    return {
        "grade": standard.grade(defects),
        "reject": standard.is_reject(defects),
        "best_side_up": standard.best_side_up(defects, fruit.mean_radius, up_in_body),
    }
