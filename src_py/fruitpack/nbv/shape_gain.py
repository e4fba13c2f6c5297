"""A gain from a shape prior: fruit are nearly round, so the target's hidden surface can be
guessed and a view scored by how much of the guess it would show.

A sphere is fitted to the target's points (least squares on |p|^2 = 2 c.p + r^2 - |c|^2, its
radius clipped to `SPHERE_RADIUS`); its surface is sampled every `point_size`, and the samples
within `SEEN_RADIUS` of a target point are the part already seen. A candidate shows a hidden
sample when the sample faces it (outward normal towards the camera) and nothing in the cloud
lies in front of it at its pixel (the cloud splatted into the candidate's depth image, the
samples given a voxel's tolerance). The gain is the share of the hidden samples the view
shows ("box"), or their count over the image's w * h ("image"), at `image_scale`.

It estimates what eval-nbv measures (coverage of the true surface added), where the empty-pixel
and voxel gains count unknown space, much of which is inside fruit or under them."""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from fruitpack.nbv.gain import NEAR, GainSettings, ViewGains, scaled_camera
from fruitpack.nbv.voxel_gain import depth_image
from fruitpack.robot.transforms import sphere_directions

SPHERE_RADIUS = (0.015, 0.08)  # m: the fitted radius is clipped to fruit sizes
SEEN_RADIUS = 0.006  # m: a sample this close to a target point is seen (eval-nbv's coverage radius)
MIN_TARGET_POINTS = 20
ELONGATED = 2.5  # main spread over the next: a capsule is fitted instead of a sphere


def fit_sphere(points: np.ndarray) -> tuple[np.ndarray, float]:
    """(centre, radius) of the least-squares sphere through the points."""
    A = np.column_stack([2.0 * points, np.ones(len(points))])
    b = np.sum(points**2, axis=1)
    x, *_ = np.linalg.lstsq(A, b, rcond=None)
    centre = x[:3]
    radius = float(np.sqrt(max(x[3] + centre @ centre, 0.0)))
    return centre, float(np.clip(radius, *SPHERE_RADIUS))


def fit_capsule(points: np.ndarray) -> tuple[np.ndarray, np.ndarray, float, float]:
    """(centre, unit axis, radius, half length of the axis segment) of a capsule along the
    points' main direction: the cross-section's centre and radius a least-squares circle of the
    points projected across the axis (the seen side of an elongated fruit is not centred on it)."""
    mean = points.mean(axis=0)
    _, _, vt = np.linalg.svd(points - mean, full_matrices=False)
    axis, e1, e2 = vt[0], vt[1], vt[2]
    xy = np.column_stack([(points - mean) @ e1, (points - mean) @ e2])
    A = np.column_stack([2.0 * xy, np.ones(len(xy))])
    sol, *_ = np.linalg.lstsq(A, np.sum(xy**2, axis=1), rcond=None)
    c2 = sol[:2]
    r = float(np.clip(np.sqrt(max(sol[2] + c2 @ c2, 0.0)), *SPHERE_RADIUS))
    along = (points - mean) @ axis
    half = max(float(along.max() - along.min()) / 2 - r, 0.0)
    centre = mean + e1 * c2[0] + e2 * c2[1] + axis * float(along.max() + along.min()) / 2
    return centre, axis, r, half


def shape_surface(target_points: np.ndarray, spacing: float):
    """(samples (M, 3), outward normals (M, 3)) of the shape fitted to the target's points: a
    capsule when they are elongated (their main spread over `ELONGATED` times the next), else a
    sphere; about one sample per spacing^2."""
    spread = np.linalg.svd(target_points - target_points.mean(axis=0), compute_uv=False)
    if spread[0] < ELONGATED * spread[1]:
        centre, r = fit_sphere(target_points)
        normals = sphere_directions(max(int(4 * np.pi * r**2 / spacing**2), 50))
        return centre + r * normals, normals
    centre, axis, r, half = fit_capsule(target_points)
    ball = sphere_directions(max(int(4 * np.pi * r**2 / spacing**2), 50))
    e1 = np.cross(axis, [1.0, 0.0, 0.0] if abs(axis[0]) < 0.9 else [0.0, 1.0, 0.0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(axis, e1)
    frame = np.column_stack([e1, e2, axis])  # capsule coordinates -> world
    caps = ball @ frame.T
    end = np.where((caps @ axis)[:, None] >= 0, axis * half, -axis * half)
    rings = max(int(2 * half / spacing), 1)
    around = max(int(2 * np.pi * r / spacing), 8)
    a = 2 * np.pi * np.arange(around) / around
    ring_normals = np.outer(np.cos(a), e1) + np.outer(np.sin(a), e2)
    heights = np.linspace(-half, half, rings)
    side = (heights[:, None, None] * axis + r * ring_normals[None]).reshape(-1, 3)
    samples = np.vstack([centre + end + r * caps, centre + side])
    normals = np.vstack([caps, np.tile(ring_normals, (rings, 1))])
    return samples, normals


def hidden_samples(target_points: np.ndarray, spacing: float):
    """(samples (M, 3), outward normals (M, 3)) of the fitted shape not yet seen."""
    samples, normals = shape_surface(target_points, spacing)
    dist, _ = cKDTree(target_points).query(samples, distance_upper_bound=SEEN_RADIUS)
    hidden = ~np.isfinite(dist)
    return samples[hidden], normals[hidden]


def shape_gains(points, target, views, K, width: int, height: int, s: GainSettings) -> ViewGains:
    """Gain of each candidate view (views: (V, 4, 4) optical-frame poses in world) for the target
    (flags over the world cloud `points`)."""
    points = np.asarray(points, float).reshape(-1, 3)
    target = np.asarray(target, bool)
    views = np.asarray(views, float).reshape(-1, 4, 4)
    V = len(views)
    Ks, w, h = scaled_camera(np.asarray(K, float), width, height, s.image_scale)
    gains, counted = np.zeros(V), np.zeros(V)
    boxes, visible = np.zeros((V, 4), int), np.zeros(V, bool)
    if target.sum() < MIN_TARGET_POINTS:
        return ViewGains(gains, counted, boxes, visible, w, h)
    samples, normals = hidden_samples(points[target], s.point_size)
    if len(samples) == 0:
        return ViewGains(gains, counted, boxes, visible, w, h)
    for k in range(V):
        R, t = views[k][:3, :3], views[k][:3, 3]
        c = (samples - t) @ R
        z = c[:, 2]
        facing = np.einsum("ij,ij->i", normals, t - samples) > 0
        ok = facing & (z > NEAR)
        zs = np.where(ok, z, 1.0)
        u = np.rint(Ks[0, 0] * c[:, 0] / zs + Ks[0, 2]).astype(np.int64)
        v = np.rint(Ks[1, 1] * c[:, 1] / zs + Ks[1, 2]).astype(np.int64)
        ok &= (u >= 0) & (u < w) & (v >= 0) & (v < h)
        if not ok.any():
            continue
        visible[k] = True
        boxes[k] = [u[ok].min(), v[ok].min(), u[ok].max() + 1, v[ok].max() + 1]
        # Only the cloud near the samples' box can hide them: the rest is not splatted.
        pc = (points - t) @ R
        zp = np.where(pc[:, 2] > NEAR, pc[:, 2], np.inf)
        up, vp = Ks[0, 0] * pc[:, 0] / zp + Ks[0, 2], Ks[1, 1] * pc[:, 1] / zp + Ks[1, 2]
        x0, y0, x1, y1 = boxes[k]
        near = np.isfinite(zp) & (up >= x0 - 4) & (up < x1 + 4) & (vp >= y0 - 4) & (vp < y1 + 4)
        depth = depth_image(pc[near], Ks, w, h, s.point_size)
        shown = ok.copy()
        shown[ok] = z[ok] <= depth[v[ok], u[ok]] + s.point_size
        counted[k] = float(shown.sum())
        gains[k] = counted[k] / (w * h) if s.normalisation == "image" else counted[k] / len(samples)
    return ViewGains(gains, counted, boxes, visible, w, h)
