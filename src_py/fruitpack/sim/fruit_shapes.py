"""Irregular per-instance fruit shapes of the field profile as convex meshes (vertex clouds:
MuJoCo collides and renders a mesh given only vertices as their convex hull).

Round kinds: the fruit's ellipsoid (half-axes a, b, c; c along its axis) with k radial lobes
about the axis, poles flattened (apple, orange, peach) or drawn out into tips (lemon). A
banana: convex pieces along a circular arc, each a swept rounded polygon of `ridges` sides,
`width` across and `thickness` in the arc's plane, tapering towards the ends."""

from __future__ import annotations

import numpy as np

from fruitpack.robot.transforms import sphere_directions

SPHERE_POINTS = 162  # an icosphere's count: fine enough for a 7 cm fruit, cheap to render
RING_POINTS = 20  # per banana cross-section
SEGMENT_OVERLAP = 0.004  # m each piece reaches past its share of the arc: no gaps at the joints


def round_fruit_vertices(
    half_axes,
    lobes_k: int = 0,
    lobe_amplitude: float = 0.0,
    lobe_phase: float = 0.0,
    flat_poles: float = 0.0,
    pointed_poles: float = 0.0,
) -> np.ndarray:
    """(N, 3) vertices in the fruit's body frame (its axis along z)."""
    a, b, c = (float(v) for v in half_axes)
    u = sphere_directions(SPHERE_POINTS)
    p = u * [a, b, c]
    azimuth = np.arctan2(u[:, 1], u[:, 0])
    equator = 1.0 - u[:, 2] ** 2  # lobes fade towards the poles
    radial = 1.0 + lobe_amplitude * np.cos(lobes_k * azimuth + lobe_phase) * equator
    p[:, :2] *= radial[:, None]
    if pointed_poles > 0:
        p[:, 2] *= 1.0 + pointed_poles * np.abs(u[:, 2]) ** 8
    if flat_poles > 0:
        cap = (1.0 - flat_poles) * c
        p[:, 2] = np.clip(p[:, 2], -cap, cap)
    return p


def _cross_section(width: float, thickness: float, ridges: int, phase: float) -> np.ndarray:
    """(RING_POINTS, 2) points (across, in-plane) of a rounded polygon of `ridges` sides."""
    alpha = np.linspace(0.0, 2 * np.pi, RING_POINTS, endpoint=False)
    sector = 2 * np.pi / ridges
    polygon = np.cos(np.pi / ridges) / np.cos(np.mod(alpha + phase, sector) - sector / 2)
    r = 0.5 * polygon + 0.5  # half polygon, half circle: the ridges are rounded
    r /= r.max()  # the ridges reach the drawn width and thickness
    return np.column_stack([0.5 * width * r * np.cos(alpha), 0.5 * thickness * r * np.sin(alpha)])


def banana_pieces(
    length: float, width: float, thickness: float, curvature: float, segments: int, ridges: int = 5, phase: float = 0.0
) -> list[np.ndarray]:
    """Vertices of each convex piece in the banana's body frame: the arc in the x-z plane, its
    middle at the origin, bending up (+z) towards both ends, as the nominal capsule banana."""
    radius = 1.0 / curvature
    angle = length / radius
    section = _cross_section(width, thickness, ridges, phase)
    pieces = []
    for i in range(segments):
        ring_points = []
        lo = -angle / 2 + i * angle / segments - SEGMENT_OVERLAP / radius
        hi = -angle / 2 + (i + 1) * angle / segments + SEGMENT_OVERLAP / radius
        for a in (lo, hi):
            s = np.clip((a + angle / 2) / angle, 0.0, 1.0)  # 0..1 along the arc
            taper = 1.0 - 0.35 * abs(2 * s - 1) ** 2
            centre = np.array([radius * np.sin(a), 0.0, radius * (1 - np.cos(a))])
            towards_centre = np.array([-np.sin(a), 0.0, np.cos(a)])
            across = np.array([0.0, 1.0, 0.0])
            ring_points.append(centre + taper * (section[:, :1] * across + section[:, 1:] * towards_centre))
        pieces.append(np.vstack(ring_points))
    return pieces


def hull_volume(points: np.ndarray) -> float:
    """Volume of the convex hull of points (m^3)."""
    from scipy.spatial import ConvexHull

    return float(ConvexHull(points).volume)
