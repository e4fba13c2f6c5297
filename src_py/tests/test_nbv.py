"""Next-best-view core: gains against a brute-force per-pixel count and scenes whose best view is
known analytically, the choice of view (threshold, predefined order, no target), fusion."""

import numpy as np
import pytest

from fruitpack.nbv import CloudFusion, GainSettings, choose_view, sphere_views, view_gains, voxel_downsample
from fruitpack.nbv.gain import scaled_camera
from fruitpack.robot.transforms import look_at_matrix
from fruitpack.sim.camera import CameraIntrinsics

CAM = CameraIntrinsics.from_fovy(640, 480, 55.0)


def look_from(eye, target=(0.0, 0.0, 0.0)):
    T = np.eye(4)
    T[:3, :3] = look_at_matrix(eye, target)
    T[:3, 3] = eye
    return T


def hemisphere(radius, center=(0.0, 0.0, 0.0), spacing=0.004):
    """The part of a sphere a camera straight above sees: its upper half, sampled about every
    `spacing` metres (a Fibonacci lattice)."""
    n = int(4 * np.pi * radius**2 / spacing**2)
    k = np.arange(n) + 0.5
    z = 1 - 2 * k / n
    phi = np.pi * (1 + 5**0.5) * k
    p = np.column_stack([np.sqrt(1 - z**2) * np.cos(phi), np.sqrt(1 - z**2) * np.sin(phi), z]) * radius
    return p[p[:, 2] >= 0] + center


def plane(lo, hi, spacing, axis):
    """Points on an axis-aligned rectangle: `axis` is the constant coordinate (lo[axis])."""
    ranges = [np.arange(lo[i], hi[i] + 1e-9, spacing) if i != axis else np.array([lo[i]]) for i in range(3)]
    return np.stack(np.meshgrid(*ranges, indexing="ij"), axis=-1).reshape(-1, 3)


def brute_force(points, target, view, settings, origin=None):
    """The pixels a view's gain counts, pixel by pixel, point by point: the empty pixels of the
    target's box, or those where a rear-side point is nearer than every cloud point."""
    Ks, w, h = scaled_camera(CAM.K, CAM.width, CAM.height, settings.image_scale)
    Tcw = np.linalg.inv(view)

    def project(pts, flag):
        out = []
        for p in pts:
            c = Tcw[:3, :3] @ p + Tcw[:3, 3]
            if c[2] <= 0.05:
                continue
            u = int(np.rint(Ks[0, 0] * c[0] / c[2] + Ks[0, 2]))
            v = int(np.rint(Ks[1, 1] * c[1] / c[2] + Ks[1, 2]))
            half = int(min(max(np.ceil(settings.point_size * Ks[0, 0] / c[2] / 2 - 0.5), 0), 3))
            out.append((u, v, c[2], half, flag))
        return out

    proj = [q for p, t in zip(points, target) for q in project([p], bool(t))]
    behind = []
    if settings.method == "rear_side":
        tp = points[target]
        for d in settings.rear_depth * np.arange(1, settings.rear_steps + 1) / settings.rear_steps:
            rays = (tp - origin) / np.linalg.norm(tp - origin, axis=1, keepdims=True)
            behind += project(tp + d * rays, True)
    tgt = [q for q in proj if q[4]] + behind
    tgt = [q for q in tgt if 0 <= q[0] < w and 0 <= q[1] < h]
    if not tgt:
        return 0, 0.0
    x0, x1 = min(q[0] for q in tgt), max(q[0] for q in tgt) + 1
    y0, y1 = min(q[1] for q in tgt), max(q[1] for q in tgt) + 1

    def covers(q, x, y):
        return abs(q[0] - x) <= q[3] and abs(q[1] - y) <= q[3]

    count = 0
    if settings.method == "rear_side":
        behind = [q for q in behind if 0 <= q[0] < w and 0 <= q[1] < h]
        for y in range(y0, y1):
            for x in range(x0, x1):
                nearest = min([q[2] for q in proj if covers(q, x, y)], default=np.inf)
                if any(covers(q, x, y) and q[2] <= nearest + settings.point_size for q in behind):
                    count += 1
    else:
        centre = np.mean([q[2] for q in tgt]) + settings.depth_margin
        counted = [q for q in proj if not settings.z_buffer or q[4] or q[2] <= centre]
        for y in range(y0, y1):
            for x in range(x0, x1):
                if not any(covers(q, x, y) for q in counted):
                    count += 1
    area = w * h if settings.normalisation == "image" else (x1 - x0) * (y1 - y0)
    return count, count / area


@pytest.mark.parametrize("method,z_buffer", [("empty_pixels", False), ("empty_pixels", True), ("rear_side", False)])
@pytest.mark.parametrize("normalisation", ["image", "box"])
def test_gains_equal_a_brute_force_per_pixel_count(method, z_buffer, normalisation, rng):
    apple = hemisphere(0.04, spacing=0.008)
    neighbour = hemisphere(0.035, center=(0.075, 0.01, -0.01), spacing=0.008)
    floor = plane((-0.15, -0.15, -0.04), (0.15, 0.15, -0.04), 0.02, axis=2)
    points = np.vstack([apple, neighbour, floor]) + rng.normal(0, 0.001, (len(apple) + len(neighbour) + len(floor), 3))
    target = np.arange(len(points)) < len(apple)
    views = [v.pose for v in sphere_views((0, 0, 0), 0.45, [0, 40, 65], 3)]
    settings = GainSettings(method=method, normalisation=normalisation, z_buffer=z_buffer, image_scale=0.25)
    origin = np.array([0.0, 0.0, 0.5])  # the camera that saw the apple: straight above
    got = view_gains(points, target, views, CAM.K, CAM.width, CAM.height, settings, origin=origin)
    for k, view in enumerate(views):
        unknown, gain = brute_force(points, target, view, settings, origin)
        assert got.unknown_px[k] == unknown, f"view {k}"
        assert got.gains[k] == pytest.approx(gain, abs=1e-12)
    assert got.target_visible.all()
    assert (got.unknown_px > 0).any()


def test_the_nearest_view_of_a_hole_wins_and_its_gain_is_the_holes_area():
    """A 12 cm square target patch on the floor with a 4 cm square hole, seen straight down
    from 0.30, 0.40 and 0.55 m: the hole's area in pixels is (0.04 f / d)^2 at scale s."""
    patch = plane((-0.06, -0.06, 0.0), (0.06, 0.06, 0.0), 0.0025, axis=2)
    patch = patch[~((np.abs(patch[:, 0]) < 0.02) & (np.abs(patch[:, 1]) < 0.02))]
    heights = [0.55, 0.30, 0.40]
    views = [look_from((0.0, 0.0, d)) for d in heights]
    s = GainSettings(image_scale=0.5, point_size=0.0025)
    got = view_gains(patch, np.ones(len(patch), bool), views, CAM.K, CAM.width, CAM.height, s)
    f = scaled_camera(CAM.K, CAM.width, CAM.height, s.image_scale)[0][0, 0]
    for k, d in enumerate(heights):
        side = 0.04 * f / d
        # The hole's edge moves by the points' squares (up to a pixel on each side).
        assert (side - 2.5) ** 2 <= got.unknown_px[k] <= (side + 0.5) ** 2, (k, got.unknown_px[k], side**2)
    choice = choose_view(["high", "low", "middle"], got.gains, 0.0)
    assert choice.index == 1, choice.reason


def walled_apple(open_side=-1):
    """An apple (its top half, as the top view sees it) with walls close on three sides: the
    side at x = open_side * 5 cm is open."""
    r, gap, sp = 0.04, 0.055, 0.004
    apple = hemisphere(r)
    back = plane((-open_side * gap, -gap, -r), (-open_side * gap, gap, 2 * r), sp, axis=0)
    left = plane((-gap, -gap, -r), (gap, -gap, 2 * r), sp, axis=1)
    right = plane((-gap, gap, -r), (gap, gap, 2 * r), sp, axis=1)
    points = np.vstack([apple, back, left, right])
    return points, np.arange(len(points)) < len(apple), apple


def test_z_buffering_finds_the_open_side_of_a_fruit_against_walls():
    """Eight views around at 60 degrees from the vertical: the walls stand in front of the
    apple in every view but the one from the open side (azimuth 0 looks from -x), where they
    stand behind it and, with z-buffering, do not count as seen: that view is chosen, with the
    gain of the apple alone."""
    points, target, apple = walled_apple(open_side=-1)
    views = [v.pose for v in sphere_views((0, 0, 0), 0.45, [60], 8)]
    zb = GainSettings(z_buffer=True, point_size=0.004)
    got = view_gains(points, target, views, CAM.K, CAM.width, CAM.height, zb)
    alone = view_gains(apple, np.ones(len(apple), bool), views, CAM.K, CAM.width, CAM.height, zb)
    assert np.argmax(got.gains) == 0, np.round(got.gains, 4)
    assert got.unknown_px[0] == alone.unknown_px[0]
    for k in (2, 4, 6):  # views facing a wall: the wall covers the apple's box
        assert got.gains[k] < 0.1 * got.gains[0], np.round(got.gains, 4)
    plain = view_gains(points, target, views, CAM.K, CAM.width, CAM.height, GainSettings(point_size=0.004))
    assert plain.gains[0] < 0.5 * got.gains[0], "without z-buffering the wall behind counts as seen"
    # The rear side (seen from straight above) shows only from the open side and its neighbours.
    rear = view_gains(
        points,
        target,
        views,
        CAM.K,
        CAM.width,
        CAM.height,
        GainSettings(method="rear_side", point_size=0.004),
        origin=(0.0, 0.0, 0.6),
    )
    assert np.argmax(rear.gains) == 0 and rear.unknown_px[0] > 100, rear.unknown_px
    assert (rear.unknown_px[2:7] == 0).all(), rear.unknown_px


def test_a_fruit_seen_from_the_top_gains_less_than_the_threshold_everywhere():
    """The thesis's case (5.1): a convex fruit seen from above, candidate views about the crate:
    no view reaches 5% of the image, so the views go in their predefined order."""
    apple = hemisphere(0.04, center=(0.0, 0.0, 0.04))
    neighbours = [hemisphere(0.04, center=(dx, dy, 0.035)) for dx, dy in [(0.085, 0.0), (-0.08, 0.03), (0.01, -0.085)]]
    points = np.vstack([apple, *neighbours])
    views = [look_from((0.0, 0.0, 0.6))] + [v.pose for v in sphere_views((0, 0, 0), 0.5, [30, 50], 8)]
    got = view_gains(points, np.arange(len(points)) < len(apple), views, CAM.K, CAM.width, CAM.height)
    assert got.gains.max() < 0.05, got.gains.max()
    assert got.gains.max() > 0.0
    names = [f"v{k}" for k in range(len(views))]
    choice = choose_view(names, got.gains, 0.05, visited=["v0"])
    assert choice.index == 1 and "predefined order" in choice.reason


def test_choose_view_rules():
    names = ["top", "a", "b", "c"]
    assert choose_view(names, [0.0, 0.02, 0.09, 0.07], 0.05, visited=["top"]).index == 2
    assert choose_view(names, [0.0, 0.02, 0.09, 0.07], 0.05, visited=["top", "b"]).index == 3
    below = choose_view(names, [0.0, 0.02, 0.04, 0.01], 0.05, visited=["top"])
    assert below.index == 1 and "predefined order" in below.reason
    none = choose_view(names, None, 0.05, visited=["top", "a"])
    assert none.index == 2 and "no target" in none.reason
    assert choose_view(names, [0.3] * 4, 0.05, visited=names).index is None
    assert choose_view(names, [0.0, float("nan"), 0.06, 0.0], 0.05, visited=["top"]).index == 2
    with pytest.raises(ValueError):
        choose_view(names, [0.1, 0.2], 0.05)


def test_a_target_out_of_every_view_has_zero_gain_and_bad_input_is_refused():
    pts = hemisphere(0.04, center=(5.0, 0.0, 0.0))
    got = view_gains(pts, np.ones(len(pts), bool), [look_from((0, 0, 0.5))], CAM.K, 640, 480)
    assert not got.target_visible[0] and got.gains[0] == 0.0
    nan = pts.copy()
    nan[::3] = np.nan
    assert view_gains(nan, np.ones(len(nan), bool), [look_from((5, 0, 0.5), (5, 0, 0))], CAM.K, 640, 480).gains[0] > 0
    with pytest.raises(ValueError, match="one flag per point"):
        view_gains(pts, np.ones(3, bool), [look_from((0, 0, 0.5))], CAM.K, 640, 480)
    with pytest.raises(ValueError, match="camera poses"):
        view_gains(pts, np.ones(len(pts), bool), np.eye(3), CAM.K, 640, 480)
    with pytest.raises(ValueError, match="normalisation"):
        GainSettings(normalisation="pixels")
    with pytest.raises(ValueError, match="origin"):
        view_gains(
            pts, np.ones(len(pts), bool), [look_from((0, 0, 0.5))], CAM.K, 640, 480, GainSettings(method="rear_side")
        )


def test_fusion_merges_by_voxel_keeps_a_bounded_history_and_clears():
    fusion = CloudFusion(voxel=0.01, max_clouds=2)
    a = np.array([[0.001, 0.001, 0.001], [0.004, 0.002, 0.003], [0.5, 0.5, 0.5]])
    fusion.add(a, target=[True, False, False])
    fusion.add(np.array([[0.0051, 0.0051, 0.0051], [0.2, 0.2, np.nan]]))
    pts, tgt = fusion.fused()
    assert len(pts) == 2  # the three points near the origin share a voxel; the NaN row is dropped
    near = np.argmin(np.linalg.norm(pts, axis=1))
    assert np.allclose(pts[near], np.mean([a[0], a[1], [0.0051] * 3], axis=0))
    assert tgt[near] and not tgt[1 - near]
    fusion.add(np.array([[1.0, 1.0, 1.0]]))
    assert len(fusion) == 2 and len(fusion.fused()[0]) == 2  # the first cloud fell out of the history
    fusion.clear()
    assert len(fusion.fused()[0]) == 0
    assert len(voxel_downsample(a, 0.01)) == 2


def test_sphere_views_look_at_the_centre_from_their_polar_angle():
    c = np.array([0.45, -0.26, 0.1])
    views = sphere_views(c, 0.5, [0, 30, 60], 8)
    assert len(views) == 1 + 8 + 8 and len({v.name for v in views}) == len(views)
    for v in views:
        axis = v.pose[:3, 2]
        to_centre = c - v.pose[:3, 3]
        assert np.linalg.norm(to_centre) == pytest.approx(0.5)
        assert np.dot(axis, to_centre / 0.5) == pytest.approx(1.0)
    assert np.degrees(np.arccos(-views[9].pose[2, 2])) == pytest.approx(60.0)
    assert views[1].pose[0, 3] < c[0]  # azimuth 0 on the robot's side (-x)
    with pytest.raises(ValueError):
        sphere_views(c, 0.5, [95], 4)


def test_one_chosen_view_covers_a_tenth_more_of_a_partly_hidden_target_in_the_sim():
    """Ten crate scenes whose top view shows the target partly (30-85% of its silhouette): the
    view chosen by the rear-side gain adds at least 0.10 of the target's true surface to the
    fused cloud, on average, more than the list's first view on the same scenes. With the
    thesis's gain (empty pixels over w * h) no view reaches 0.05 on these scenes, as the thesis
    found (5.1): the predefined order takes over, so it chooses the list's view."""
    from fruitpack.evaluation.nbv import evaluate
    from fruitpack.nbv import load_nbv_settings

    r = evaluate(
        "apple",
        10,
        0,
        grasps=False,
        settings=load_nbv_settings(method="rear_side", normalisation="image", min_gain=0.005),
        policies=("top", "list", "gain"),
        gains=["rear_side", "empty_pixels"],
    )
    p = r["policies"]
    assert r["scenes"] == 10 and list(p) == ["top", "list", "gain", "gain:empty_pixels"]
    assert 0.1 < r["coverage_before"] < 0.5, r
    assert p["top"]["coverage_gain"] == 0.0 and p["top"]["views"] == {"-": 10}
    assert p["gain"]["coverage_gain"] >= 0.10 and r["above_min_gain"] >= 8, p
    assert r["paired"]["gain_minus_list_coverage"] > 0.0, r["paired"]
    assert p["gain:empty_pixels"]["chose_other_share"] == 0.0, p  # the list's view every time
    assert p["gain:empty_pixels"]["coverage_gain"] == pytest.approx(p["list"]["coverage_gain"])
    assert set(r["gains_ms"]) == {"rear_side", "empty_pixels"}


def test_the_planner_finds_the_target_in_the_fused_cloud_through_the_latest_mask():
    """The target in a fused cloud through the latest view's mask: points on the apple's hidden
    side are taken, the floor 3 cm below it (inside the mask's cone) is not; the planner chooses
    by gain, and with no target the next view in the list."""
    from fruitpack.nbv import CandidateView, load_nbv_settings
    from fruitpack.nbv.planner import NextBestViewPlanner, target_in_view

    apple = hemisphere(0.04, center=(0.0, 0.0, 0.04))
    floor = plane((-0.1, -0.1, -0.03), (0.1, 0.1, -0.03), 0.005, axis=2)  # 3 cm below the apple, under it too
    top = look_from((0.0, 0.0, 0.5))
    T_cw = np.linalg.inv(top)
    cam = lambda pts: pts @ T_cw[:3, :3].T + T_cw[:3, 3]  # noqa: E731
    # The true mask: the apple's disc in the top view.
    vv, uu = np.mgrid[0:480, 0:640]
    c = cam(np.array([[0.0, 0.0, 0.04]]))[0]
    centre = CAM.K @ (c / c[2])
    r_px = CAM.fx * 0.04 / np.sqrt(c[2] ** 2 - 0.04**2) + 1.5  # the sphere's silhouette, a pixel's rounding more
    mask = (uu - centre[0]) ** 2 + (vv - centre[1]) ** 2 <= r_px**2
    seen = cam(apple)[:, 2]
    hidden_side = np.array([[0.04, 0.0, 0.03], [-0.035, 0.01, 0.025]])  # below the apple's equator
    flags = target_in_view(np.vstack([apple, hidden_side, floor]), top, CAM.K, mask, seen)
    assert flags[: len(apple) + 2].all() and not flags[len(apple) + 2 :].any()

    settings = load_nbv_settings(method="rear_side", min_gain=0.0)
    views = [CandidateView("top", top)] + [
        CandidateView(f"v{k}", v.pose) for k, v in enumerate(sphere_views((0, 0, 0), 0.45, [50], 4))
    ]
    planner = NextBestViewPlanner(settings, views)
    instances = mask.astype(np.uint8)
    planner.add_view(cam(np.vstack([apple, floor])), top, CAM.K, instances, 1)
    res = planner.choose(640, 480, ["top"])
    assert res.view is not None and res.view.name != "top" and "best gain" in res.reason
    assert res.target_points >= 0.9 * len(apple) and res.gains.max() > 0
    planner.add_view(cam(floor), top, CAM.K, instances, 0)
    res = planner.choose(640, 480, ["top", "v0"])
    assert res.view.name == "v1" and "no target" in res.reason
    planner.reset()
    assert planner.choose(640, 480, []).fused_points == 0
