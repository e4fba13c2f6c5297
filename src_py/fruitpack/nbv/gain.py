"""Information gain of candidate views (thesis eq. 3.6), vectorised over views and points.

`empty_pixels` (the thesis): the current cloud is reprojected into every candidate view as a
black image. A pixel of the target's projected bounding box that no point lands on is unknown
space the view would look at; the gain is the number of such pixels over the image's w * h
(the thesis's form, to which the 0.05 threshold applies) or over the box's area.

`rear_side` (Isler et al.'s rear-side voxels, the thesis's inspiration): the space just behind
the target's seen surface, its points pushed away from the camera that saw them by up to
`rear_depth`, is what a new view should show. The gain counts the pixels where that space is
in sight, nearer than any point of the cloud at that pixel, over w * h or over the box (of the
target and its rear side) area. On the sim's crates it predicts how much of a fruit a view
adds far better than empty pixels do (see the eval-nbv results in the package README).

Details the thesis leaves open, fixed here:
- The images are rendered at `image_scale` of the camera's resolution and every point covers a
  square of its own footprint (`point_size` seen at its depth, at least one pixel). A voxel-grid
  cloud is too sparse for full resolution: a 5 mm voxel at 0.5 m spans about 5 pixels, so a
  fully observed surface would read as mostly empty. Over w * h the gain is a share, so the
  scale changes it only through the footprint's rounding.
- The target's box is the bounding box of its own points' projections, clipped to the image.
- With `z_buffer` (empty_pixels only), points behind the target do not count as seen: its
  unseen back would hide them. A point other than the target's counts only when it lies no
  deeper in that view than the target's centre (the mean depth of its points, plus
  `depth_margin`); anything deeper would be inside the fruit if it were not behind it. Without
  it (the thesis) every point counts.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

PIXEL_METHODS = ("empty_pixels", "rear_side")
VOXEL_METHODS = ("unknown_voxels", "rear_voxels")  # fruitpack.nbv.voxel_gain
SHAPE_METHODS = ("shape_prior",)  # fruitpack.nbv.shape_gain
METHODS = PIXEL_METHODS + VOXEL_METHODS + SHAPE_METHODS
NORMALISATIONS = ("image", "box")
NEAR = 0.05  # m: points nearer to a candidate camera than this are not projected
MAX_HALF_SIDE = 3  # px: a point's square is at most 7 x 7 pixels


@dataclass(frozen=True)
class GainSettings:
    method: str = "empty_pixels"  # or "rear_side"
    normalisation: str = "image"  # "image": over w * h (thesis eq. 3.6); "box": over the box's area
    z_buffer: bool = False
    image_scale: float = 0.25
    point_size: float = 0.005  # m: a point's footprint (the cloud's voxel size)
    depth_margin: float = 0.0  # m: with z_buffer, a point this far behind the target's centre still counts
    rear_depth: float = 0.02  # m: rear_side looks this far behind the seen surface
    rear_steps: int = 4  # layers of that space
    region_margin: float = 0.03  # m: voxel gains: the grid pads the target's points by this
    unknown_occupancy: float = 0.5  # voxel gains: the chance an unknown voxel stops a ray (Isler et al.)
    ray_stride: int = 2  # voxel gains: a ray through every this-th pixel (at image_scale)

    def __post_init__(self):
        if self.method not in METHODS:
            raise ValueError(f"method must be one of {METHODS}, not '{self.method}'")
        if self.method == "rear_side" and not (self.rear_depth > 0 and self.rear_steps >= 1):
            raise ValueError("rear_side needs rear_depth > 0 and rear_steps >= 1")
        if self.normalisation not in NORMALISATIONS:
            raise ValueError(f"normalisation must be one of {NORMALISATIONS}, not '{self.normalisation}'")
        if not 0.0 < self.image_scale <= 1.0:
            raise ValueError(f"image_scale must be in (0, 1], not {self.image_scale}")
        if not self.region_margin >= 0.0 or not 0.0 <= self.unknown_occupancy <= 1.0 or self.ray_stride < 1:
            raise ValueError("voxel gains need region_margin >= 0, unknown_occupancy in [0, 1] and ray_stride >= 1")
        if not self.point_size > 0.0:
            raise ValueError(f"point_size must be positive, not {self.point_size}")


@dataclass
class ViewGains:
    gains: np.ndarray  # (V,) the gain of each view; 0 where the target is not in view
    unknown_px: np.ndarray  # (V,) pixels counted: empty ones of the box, or where the rear side shows
    boxes: np.ndarray  # (V, 4) x0, y0, x1, y1 (exclusive) at the scaled resolution; zeros where not in view
    target_visible: np.ndarray  # (V,) bool: some target point projects into the image
    width: int  # of the scaled images
    height: int


def scaled_camera(K: np.ndarray, width: int, height: int, scale: float):
    """Intrinsics and image size of a camera rendered at `scale` of its resolution (pixel
    centres at integer coordinates, as in K)."""
    w, h = max(int(round(width * scale)), 1), max(int(round(height * scale)), 1)
    sx, sy = w / width, h / height
    Ks = np.array(K, float).copy()
    Ks[0, 0] *= sx
    Ks[0, 2] = (K[0, 2] + 0.5) * sx - 0.5
    Ks[1, 1] *= sy
    Ks[1, 2] = (K[1, 2] + 0.5) * sy - 0.5
    return Ks, w, h


def _validate(points, target, views, K):
    points = np.asarray(points, float)
    if points.ndim != 2 or points.shape[1] != 3:
        raise ValueError(f"points must be (N, 3), not {points.shape}")
    target = np.asarray(target, bool)
    if target.shape != (len(points),):
        raise ValueError(f"target must be one flag per point ({len(points)}), not {target.shape}")
    views = np.asarray(views, float)
    if views.ndim == 2:
        views = views[None]
    if views.ndim != 3 or views.shape[1:] != (4, 4):
        raise ValueError(f"views must be (V, 4, 4) camera poses, not {views.shape}")
    K = np.asarray(K, float)
    if K.shape != (3, 3):
        raise ValueError(f"K must be 3 x 3, not {K.shape}")
    finite = np.isfinite(points).all(axis=1)
    if not np.isfinite(views).all() or not np.isfinite(K).all():
        raise ValueError("views and K must be finite")
    return points[finite], target[finite], views, K


def view_gains(
    points, target, views, K, width: int, height: int, settings: GainSettings | None = None, origin=None
) -> ViewGains:
    """Gain of each candidate view for the target.

    points: (N, 3) the cloud in world (non-finite rows are dropped); target: (N,) bool, the
    target's points; views: (V, 4, 4) poses in world of the candidate cameras' optical frames
    (z forward); K, width, height: the camera's intrinsics at full resolution; origin: the
    position in world of the camera that saw the target (rear_side needs it)."""
    s = settings or GainSettings()
    if s.method not in PIXEL_METHODS:
        raise ValueError(f"view_gains computes {PIXEL_METHODS}; {s.method} is fruitpack.nbv.voxel_gain's")
    points, target, views, K = _validate(points, target, views, K)
    rear = s.method == "rear_side"
    if rear and (origin is None or np.shape(origin) != (3,) or not np.isfinite(origin).all()):
        raise ValueError("rear_side gains need the origin (x, y, z) of the camera that saw the target")
    Ks, w, h = scaled_camera(K, width, height, s.image_scale)
    V = len(views)
    gains, unknown = np.zeros(V), np.zeros(V, int)
    if not target.any():
        return ViewGains(gains, unknown, np.zeros((V, 4), int), np.zeros(V, bool), w, h)

    R_cw = np.transpose(views[:, :3, :3], (0, 2, 1))
    t_cw = -np.einsum("vij,vj->vi", R_cw, views[:, :3, 3])
    # The target's box and depth in every view first, from its own points (and its rear side).
    n_target = int(target.sum())
    box_points = (
        points[target]
        if not rear
        else np.vstack([points[target], rear_side(points[target], origin, s.rear_depth, s.rear_steps)])
    )
    tu, tv, tz = _project(box_points, R_cw, t_cw, Ks)
    tu, tv = np.rint(tu).astype(np.int64), np.rint(tv).astype(np.int64)
    t_in = (tz > NEAR) & (tu >= 0) & (tu < w) & (tv >= 0) & (tv < h)
    visible = t_in.any(axis=1)
    big = np.iinfo(np.int64).max
    boxes = np.stack(
        [
            np.where(t_in, tu, big).min(axis=1),
            np.where(t_in, tv, big).min(axis=1),
            np.where(t_in, tu, -1).max(axis=1) + 1,
            np.where(t_in, tv, -1).max(axis=1) + 1,
        ],
        axis=1,
    )
    boxes[~visible] = 0
    seen_in = t_in[:, :n_target]
    centre = np.where(seen_in, tz[:, :n_target], 0.0).sum(axis=1) / np.maximum(seen_in.sum(axis=1), 1) + s.depth_margin
    # Then every point, keeping in each view only those whose square can reach the box.
    u, v, z = _project(points, R_cw, t_cw, Ks)
    m = MAX_HALF_SIDE
    # A pixel's worth wider in sub-pixel terms than the rounded test that follows.
    near_box = (
        (z > NEAR)
        & (u >= boxes[:, 0:1] - m - 1)
        & (u < boxes[:, 2:3] + m + 1)
        & (v >= boxes[:, 1:2] - m - 1)
        & (v < boxes[:, 3:4] + m + 1)
    )
    if s.z_buffer and not rear:
        near_box &= target[None, :] | (z <= centre[:, None])
    for k in np.flatnonzero(visible):
        x0, y0, x1, y1 = boxes[k]
        bw, bh = x1 - x0, y1 - y0
        sel = near_box[k]
        zk = z[k][sel]
        half = _half_sides(s.point_size * Ks[0, 0], zk)
        uk, vk = np.rint(u[k][sel]).astype(np.int64) - x0, np.rint(v[k][sel]).astype(np.int64) - y0
        if not rear:
            unknown[k] = int(bw * bh - _splat(uk, vk, half, bw, bh).sum())
        else:
            buf = np.full(bw * bh, np.inf)
            pix, src = _square_pixels(uk, vk, half, bw, bh)
            np.minimum.at(buf, pix, zk[src])
            r_in = t_in[k, n_target:]
            rz = tz[k, n_target:][r_in]
            pix, src = _square_pixels(
                tu[k, n_target:][r_in] - x0,
                tv[k, n_target:][r_in] - y0,
                _half_sides(s.point_size * Ks[0, 0], rz),
                bw,
                bh,
            )
            in_sight = rz[src] <= buf[pix] + s.point_size
            unknown[k] = len(np.unique(pix[in_sight]))
        gains[k] = unknown[k] / float(w * h if s.normalisation == "image" else bw * bh)
    return ViewGains(gains, unknown, boxes, visible, w, h)


def box_shares(target_points, views, K, width: int, height: int) -> np.ndarray:
    """(V,) the share of each view's image that the target's projected bounding box covers
    (clipped to the image; 0 out of view): the most the thesis's gain (empty pixels of that box
    over w * h) can reach from that view, whatever the cloud shows."""
    pts = np.asarray(target_points, float).reshape(-1, 3)
    views = np.asarray(views, float).reshape(-1, 4, 4)
    if len(pts) == 0:
        return np.zeros(len(views))
    R_cw = np.transpose(views[:, :3, :3], (0, 2, 1))
    t_cw = -np.einsum("vij,vj->vi", R_cw, views[:, :3, 3])
    u, v, z = _project(pts, R_cw, t_cw, np.asarray(K, float))
    front = z > NEAR
    big = np.inf
    x0 = np.clip(np.where(front, u, big).min(axis=1), 0, width)
    x1 = np.clip(np.where(front, u, -big).max(axis=1), 0, width)
    y0 = np.clip(np.where(front, v, big).min(axis=1), 0, height)
    y1 = np.clip(np.where(front, v, -big).max(axis=1), 0, height)
    area = np.maximum(x1 - x0, 0) * np.maximum(y1 - y0, 0)
    return np.where(front.any(axis=1), area / (width * height), 0.0)


def rear_side(target_points: np.ndarray, origin, depth: float, steps: int) -> np.ndarray:
    """The space behind the seen surface: every point pushed away from `origin` along its ray,
    `steps` layers down to `depth`."""
    rays = target_points - np.asarray(origin, float)
    rays /= np.maximum(np.linalg.norm(rays, axis=1, keepdims=True), 1e-9)
    return np.vstack([target_points + d * rays for d in depth * np.arange(1, steps + 1) / steps])


def _half_sides(f_times_size: float, z: np.ndarray) -> np.ndarray:
    """Each point covers an odd square, centred on its pixel, at least as wide as its footprint,
    so a surface sampled at the voxel size closes up."""
    return np.clip(np.ceil(f_times_size / z / 2.0 - 0.5), 0, MAX_HALF_SIDE).astype(np.int64)


def _square_pixels(u: np.ndarray, v: np.ndarray, half: np.ndarray, bw: int, bh: int):
    """(flat pixel index, point index) of every box pixel covered by each point's square."""
    pix, src = [], []
    idx = np.arange(len(u))
    for r in range(int(half.max()) + 1 if len(half) else 0):
        sel = half >= r
        us, vs, ids = u[sel], v[sel], idx[sel]
        for dx in range(-r, r + 1):
            for dy in range(-r, r + 1):
                if max(abs(dx), abs(dy)) != r:
                    continue
                uu, vv = us + dx, vs + dy
                inside = (uu >= 0) & (uu < bw) & (vv >= 0) & (vv < bh)
                pix.append(vv[inside] * bw + uu[inside])
                src.append(ids[inside])
    if not pix:
        return np.zeros(0, np.int64), np.zeros(0, np.int64)
    return np.concatenate(pix), np.concatenate(src)


def _project(points: np.ndarray, R_cw: np.ndarray, t_cw: np.ndarray, Ks: np.ndarray):
    """Sub-pixel coordinates and depth of every point in every view: three (V, N) arrays; points
    at or behind the near plane get depth <= NEAR and meaningless pixels. One matrix product
    for all views (a batched 3 x 3 product per view is several times slower)."""
    V = len(R_cw)
    A = (R_cw.reshape(3 * V, 3) @ points.T + t_cw.reshape(3 * V, 1)).reshape(V, 3, -1)
    x, y, z = A[:, 0], A[:, 1], A[:, 2]
    inv = 1.0 / np.where(z > NEAR, z, 1.0)
    x *= inv
    y *= inv
    return Ks[0, 0] * x + Ks[0, 2], Ks[1, 1] * y + Ks[1, 2], z


def _splat(u: np.ndarray, v: np.ndarray, half: np.ndarray, bw: int, bh: int) -> np.ndarray:
    """bh x bw bool image of the pixels covered by squares of half-side `half` centred at the
    integer pixels (u, v): per half-side, the centres on a padded canvas dilated by a separable
    window."""
    seen = np.zeros((bh, bw), bool)
    for r in np.unique(half):
        r = int(r)
        sel = half == r
        uu, vv = u[sel] + r, v[sel] + r
        inside = (uu >= 0) & (uu < bw + 2 * r) & (vv >= 0) & (vv < bh + 2 * r)
        canvas = np.zeros((bh + 2 * r, bw + 2 * r), bool)
        canvas[vv[inside], uu[inside]] = True
        rows = canvas[:, 0:bw].copy()
        for d in range(1, 2 * r + 1):
            rows |= canvas[:, d : d + bw]
        for d in range(2 * r + 1):
            seen |= rows[d : d + bh, :]
    return seen
