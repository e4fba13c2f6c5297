"""The volumetric gains (fruitpack.nbv.voxel_gain) on grids whose states are known: a floor seen
from above, rays through a wall, the rear side of a slab; and the view policies
(fruitpack.nbv.policy) and the planner's record of what the predefined order would have taken."""

import numpy as np
import pytest

from fruitpack.nbv import GainSettings, choose_view, load_nbv_settings, sphere_views
from fruitpack.nbv.planner import NextBestViewPlanner
from fruitpack.nbv.policy import POLICIES
from fruitpack.nbv.views import CandidateView
from fruitpack.nbv.voxel_gain import (
    FREE,
    OCCUPIED,
    UNKNOWN,
    OccupancyGrid,
    ViewCloud,
    cast,
    grid_gains,
    integrate,
    voxel_gains,
)
from fruitpack.robot.transforms import look_at_matrix
from fruitpack.sim.camera import CameraIntrinsics

CAM = CameraIntrinsics.from_fovy(640, 480, 55.0)
VOXEL = 0.005


def look_from(eye, target=(0.0, 0.0, 0.0)):
    T = np.eye(4)
    T[:3, :3] = look_at_matrix(eye, target)
    T[:3, 3] = eye
    return T


def floor(half=0.15, z=0.0, spacing=0.0025):
    g = np.arange(-half, half + 1e-9, spacing)
    x, y = np.meshgrid(g, g)
    return np.column_stack([x.ravel(), y.ravel(), np.full(x.size, z)])


def voxels(method, **kw):
    return GainSettings(method=method, normalisation="box", point_size=VOXEL, **kw)


def test_a_floor_seen_from_above_is_free_above_occupied_on_and_unknown_below():
    """The grid about a 4 cm patch of a floor seen from 0.5 m straight above: every voxel
    whose centre lies a voxel or more above the floor is free, those on it occupied, those a
    voxel or more below it unknown."""
    pts = floor()
    patch = pts[(np.abs(pts[:, 0]) < 0.02) & (np.abs(pts[:, 1]) < 0.02)]
    s = voxels("unknown_voxels", region_margin=0.02)
    grid = integrate([ViewCloud(pts, look_from((0, 0, 0.5)))], patch, CAM.K, CAM.width, CAM.height, s)
    z = grid.centres()[:, 2]
    state = grid.state.ravel()
    assert (state[z > VOXEL] == FREE).all(), np.bincount(state[z > VOXEL])
    assert (state[np.abs(z) < VOXEL / 2] == OCCUPIED).all()
    assert (state[z < -VOXEL] == UNKNOWN).all()


def test_rays_visit_each_voxel_they_cross_once_in_order():
    grid = OccupancyGrid(np.array([-0.05, -0.05, -0.05]), VOXEL, np.zeros((20, 20, 20), np.int8))
    origin = np.array([0.3, 0.2, 0.4])
    dirs = np.array([[-0.3, -0.2, -0.4], [0.01 - 0.3, -0.02 - 0.2, 0.005 - 0.4], [1.0, 0.0, 0.0]])
    dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
    flat, enters = cast(grid, origin, dirs)
    assert enters.tolist() == [True, True, False]
    centres = grid.centres()
    for r in (0, 1):
        idx = flat[r][flat[r] >= 0]
        assert len(idx) >= 20 and len(np.unique(idx)) == len(idx)
        c = centres[idx] - origin
        t = c @ dirs[r]
        assert np.all(np.diff(t) > 0)  # ordered along the ray
        off = np.linalg.norm(c - t[:, None] * dirs[r], axis=1)
        assert off.max() <= VOXEL * np.sqrt(3) / 2 + 1e-9  # each one on the ray


def test_an_occupied_wall_hides_the_unknown_space_behind_it():
    """An all-unknown grid: a view's rays each count 1 + 0.5 + 0.25 + ... (Isler et al.'s
    visibility), about 2. With an occupied wall at x = -4 cm, views from -x see nothing."""
    shape = (20, 20, 20)
    grid = OccupancyGrid(np.array([-0.05, -0.05, -0.05]), VOXEL, np.full(shape, UNKNOWN, np.int8))
    views = [look_from((-0.4, 0.0, 0.0)), look_from((0.4, 0.0, 0.0))]
    s = voxels("unknown_voxels")
    open_ = grid_gains(grid, views, CAM.K, CAM.width, CAM.height, s)
    assert open_.gains == pytest.approx([2.0, 2.0], abs=0.02)
    grid.state[2] = OCCUPIED  # voxels whose x index is 2: x in [-4, -3.5] cm
    walled = grid_gains(grid, views, CAM.K, CAM.width, CAM.height, s)
    # The two voxels before the wall (oblique rays cross a few more).
    assert walled.gains[0] == pytest.approx(1.0 + 0.5, abs=0.05)
    assert walled.gains[1] == pytest.approx(2.0, abs=0.02)


def test_the_rear_side_of_a_slab_shows_only_from_behind():
    """Free space, an occupied slab at z = 0 and one unknown layer under it: from below every
    ray that meets the slab counts a rear-side voxel, from above none."""
    shape = (20, 20, 20)
    grid = OccupancyGrid(np.array([-0.05, -0.05, -0.05]), VOXEL, np.full(shape, FREE, np.int8))
    grid.state[4:16, 4:16, 10] = OCCUPIED
    grid.state[4:16, 4:16, 9] = UNKNOWN
    below, above = look_from((0.0, 0.01, -0.4)), look_from((0.0, 0.01, 0.4))
    got = grid_gains(grid, [below, above], CAM.K, CAM.width, CAM.height, voxels("rear_voxels"))
    assert got.gains[1] == 0.0
    slab_share = 12**2 / 20**2  # of the rays into the grid, about those that meet the slab
    assert got.gains[0] == pytest.approx(slab_share, rel=0.25), got.gains


@pytest.mark.parametrize("method", ["unknown_voxels", "rear_voxels"])
def test_a_fruit_seen_from_above_gains_more_from_the_side_than_from_above(method):
    """A sphere's upper half on a floor, both seen from 0.6 m above: looking from there again
    shows nothing new; every side view at 60 degrees shows its hidden lower part."""
    r = 0.04
    n = 4000
    k = np.arange(n) + 0.5
    zc = 1 - 2 * k / n
    phi = np.pi * (1 + 5**0.5) * k
    ball = np.column_stack([np.sqrt(1 - zc**2) * np.cos(phi), np.sqrt(1 - zc**2) * np.sin(phi), zc]) * r + [0, 0, r]
    top = look_from((0.0, 0.0, 0.6))
    seen = ball[ball[:, 2] >= r]
    ground = floor()
    ground = ground[np.linalg.norm(ground[:, :2], axis=1) > r]  # under the ball from above: hidden
    cloud = ViewCloud(np.vstack([seen, ground]), top)
    views = [top] + [v.pose for v in sphere_views((0, 0, 0.02), 0.45, [60], 8)]
    got = voxel_gains([cloud], seen, views, CAM.K, CAM.width, CAM.height, voxels(method))
    assert got.gains[1:].min() > 3 * got.gains[0], np.round(got.gains, 3)
    assert voxel_gains([cloud], np.zeros((0, 3)), views, CAM.K, 640, 480, voxels(method)).gains.max() == 0.0


def test_policies_choose_by_their_rule_and_name_the_list_view():
    names = ["top", "a", "b", "c"]
    gains = [0.0, 0.02, 0.09, 0.07]
    top = choose_view(names, gains, 0.05, ["top"], "top")
    assert top.index is None and top.list_index == 1
    assert choose_view(names, gains, 0.05, ["top", "a"], "list").index == 2
    best = choose_view(names, gains, 0.05, ["top"], "gain")
    assert (best.index, best.list_index) == (2, 1)
    rng = np.random.default_rng(4)
    picks = [choose_view(names, gains, 0.05, ["top", "c"], "random", rng).index for _ in range(200)]
    assert set(picks) == {1, 2}  # never a visited view, every open one
    again = [choose_view(names, gains, 0.05, ["top", "c"], "random", np.random.default_rng(4)).index for _ in range(3)]
    assert len(set(again)) == 1  # one generator seed, one choice
    with pytest.raises(ValueError, match="policy"):
        choose_view(names, gains, 0.05, [], "best")
    with pytest.raises(ValueError, match="generator"):
        choose_view(names, gains, 0.05, [], "random")
    with pytest.raises(ValueError, match="nbv.policy"):
        load_nbv_settings(policy="best")


@pytest.mark.parametrize("policy", POLICIES)
def test_the_planner_records_the_list_view_and_skips_gains_for_top(policy):
    """A 4 cm sphere's top seen from above; candidates: the top view and four side views. The
    gain policy takes a side view by gain, list the first open one, top none."""
    settings = load_nbv_settings(policy=policy, method="unknown_voxels", normalisation="box", min_gain=0.05)
    views = [CandidateView("top", look_from((0, 0, 0.6)))] + [
        CandidateView(f"s{k}", v.pose) for k, v in enumerate(sphere_views((0, 0, 0.02), 0.45, [60], 4))
    ]
    planner = NextBestViewPlanner(settings, views)
    ground = floor(0.1)
    ball = ground[np.linalg.norm(ground[:, :2], axis=1) < 0.04]
    ball[:, 2] = 0.04 + np.sqrt(np.maximum(0.04**2 - np.sum(ball[:, :2] ** 2, axis=1), 0))
    ground = ground[np.linalg.norm(ground[:, :2], axis=1) > 0.04]
    T = look_from((0, 0, 0.6))
    world = np.vstack([ball, ground])
    Tinv = np.linalg.inv(T)
    cam = world @ Tinv[:3, :3].T + Tinv[:3, 3]
    u = np.rint(CAM.K[0, 0] * cam[:, 0] / cam[:, 2] + CAM.K[0, 2]).astype(int)
    v = np.rint(CAM.K[1, 1] * cam[:, 1] / cam[:, 2] + CAM.K[1, 2]).astype(int)
    instances = np.zeros((CAM.height, CAM.width), np.uint8)
    own = np.arange(len(world)) < len(ball)
    instances[v[own], u[own]] = 1
    planner.add_view(cam, T, CAM.K, instances, 1)
    res = planner.choose(CAM.width, CAM.height, ["top"])
    assert res.list_view == "s0" and res.policy == policy
    if policy == "top":
        assert res.view is None and not res.gains.any()
    else:
        assert res.gains[1:].min() > 0 and res.target_points > 100
        if policy == "list":
            assert res.view.name == "s0"
        if policy == "gain":
            assert res.view.name == f"s{int(np.argmax(res.gains[1:]))}" and "best gain" in res.reason


def test_the_evaluation_summary_pairs_policies_on_the_same_scenes():
    """eval-nbv's summary from scene outcomes whose figures are known: per-policy means and
    Wilson intervals, gain - list coverage and gain - top success paired per scene, and fused
    against last-view-only grasps on the views gain took."""
    from fruitpack.evaluation.nbv import NbvSceneOutcome, PolicyOutcome, summarise

    outcomes = []
    for k in range(10):
        o = NbvSceneOutcome(k, 0, 0.5, 0.30, "sphere_p30_a0")
        o.policies["top"] = PolicyOutcome("", "", 0.0, 0.30, 0.0, success=k < 3)
        o.policies["list"] = PolicyOutcome("sphere_p30_a0", "", 0.1, 0.35, 0.1, success=k < 4, success_last=k < 2)
        gain_view = "sphere_p60_a2" if k % 2 else "sphere_p30_a0"
        o.policies["gain"] = PolicyOutcome(gain_view, "", 0.3, 0.45 if k % 2 else 0.35, 30.0, k < 6, k < 1)
        o.policies["oracle"] = PolicyOutcome("sphere_p45_a3", "", 0.2, 0.50, 0.0, k < 7, k < 3)
        o.gains_ms["rear_side"] = 30.0
        outcomes.append(o)
    s = summarise(outcomes, grasps=True)
    p = s["policies"]
    assert p["top"]["coverage_gain"] == 0.0 and p["list"]["coverage_gain"] == pytest.approx(0.05)
    assert p["gain"]["coverage_gain"] == pytest.approx(0.10) and p["gain"]["chose_other_share"] == 0.5
    assert p["gain"]["grasp_success"] == 0.6 and p["gain"]["trials"] == 10
    assert p["gain"]["grasp_success_ci95"] == pytest.approx([0.3127, 0.8318], abs=1e-3)
    assert s["paired"]["gain_minus_list_coverage"] == pytest.approx(0.05)
    lo, hi = s["paired"]["gain_minus_list_coverage_ci95"]
    assert lo < 0.05 < hi and hi - lo < 0.1
    assert s["paired"]["gain_minus_top_success"] == pytest.approx(0.3)
    assert s["paired"]["oracle_minus_list_coverage"] == pytest.approx(0.15)
    assert s["paired"]["oracle_minus_gain_coverage"] == pytest.approx(0.10)
    f = s["fused_vs_last"]
    assert (f["fused_success"], f["last_success"], f["scenes"]) == (0.6, 0.1, 10)
    assert f["fused_minus_last"] == pytest.approx(0.5)
    assert s["gains_ms"] == {"rear_side": 30.0}


def test_the_thesis_gain_is_bounded_by_the_targets_box_share_of_the_image():
    """Why the thesis's gain (empty box pixels over w * h) never reaches 0.05 on a crate: a 4 cm
    radius fruit 0.5 m away spans a box of about (2 r f / d)^2 pixels, 1.8 % of a 640 x 480 image;
    only a view nearer than 0.30 m would give it 5 %."""
    from fruitpack.nbv.gain import box_shares

    n = 2000
    k = np.arange(n) + 0.5
    z = 1 - 2 * k / n
    phi = np.pi * (1 + 5**0.5) * k
    ball = np.column_stack([np.sqrt(1 - z**2) * np.cos(phi), np.sqrt(1 - z**2) * np.sin(phi), z]) * 0.04
    shares = box_shares(
        ball, [look_from((0, 0, 0.5)), look_from((0, 0, 0.25)), look_from((0, 0, -0.5), (0, 0, -1))], CAM.K, 640, 480
    )
    f = CAM.K[0, 0]
    expected = (2 * 0.04 * f / np.sqrt(0.5**2 - 0.04**2)) ** 2 / (640 * 480)  # the silhouette of a sphere
    assert shares[0] == pytest.approx(expected, rel=0.05) and shares[0] < 0.02
    assert shares[1] > 0.05  # four times the area at half the distance
    assert shares[2] == 0.0  # behind the camera


def test_the_true_surface_of_a_field_profile_fruit_covers_its_convex_meshes():
    """eval-nbv's coverage is measured on the fruit's true surface: for the field profile's
    irregular meshes, the hull faces MuJoCo collides with, one sample per 4 mm x 4 mm."""
    from fruitpack.evaluation.surface import SURFACE_SPACING, _hull, surface_samples
    from fruitpack.sim.world import SimWorld

    world = SimWorld.build("apple", 3, 5, robot="free_hand", realism="field")
    try:
        m = world.model
        body = world.fruit_body_ids[0]
        own = [g for g in range(m.ngeom) if m.geom_bodyid[g] == body]
        assert any("_defect" in m.geom(g).name for g in own)  # this apple carries a skin defect's patch
        geoms = [g for g in own if "_defect" not in m.geom(g).name]
        assert [int(m.geom_type[g]) for g in geoms] == [7]  # one convex mesh: the patch is not its surface
        hull = _hull(m, world.data, geoms[0])
        samples = surface_samples(world, 0)
        offset = samples @ hull.equations[:, :3].T + hull.equations[:, 3]
        assert np.abs(offset.max(axis=1)).max() < 1e-9  # on the hull: on one face plane, inside the others
        assert len(samples) == pytest.approx(hull.area / SURFACE_SPACING**2, rel=0.02)
    finally:
        world.close()


def test_the_shape_prior_fits_the_fruit_and_scores_the_views_that_show_its_hidden_side():
    """The upper half of a 4 cm sphere seen from above: the fitted sphere is the true one, its
    lower half is hidden; the top view shows none of it, views at 60 degrees about a quarter
    each (0.22-0.24), and a wall in front of one view hides it there. An elongated target (a banana's upper half) is fitted with a capsule."""
    from fruitpack.nbv.shape_gain import fit_capsule, fit_sphere, shape_gains

    r, centre = 0.04, np.array([0.0, 0.0, 0.04])
    n = 4000
    k = np.arange(n) + 0.5
    zc = 1 - 2 * k / n
    phi = np.pi * (1 + 5**0.5) * k
    ball = np.column_stack([np.sqrt(1 - zc**2) * np.cos(phi), np.sqrt(1 - zc**2) * np.sin(phi), zc]) * r + centre
    seen = ball[ball[:, 2] >= centre[2]]
    c, rr = fit_sphere(seen)
    assert np.linalg.norm(c - centre) < 1e-3 and rr == pytest.approx(r, abs=1e-3)
    views = [look_from((0, 0, 0.6), centre)] + [v.pose for v in sphere_views((0, 0, 0.02), 0.45, [60], 4)]
    s = GainSettings(method="shape_prior", normalisation="box", point_size=VOXEL)
    got = shape_gains(seen, np.ones(len(seen), bool), views, CAM.K, CAM.width, CAM.height, s)
    assert got.gains[0] == 0.0
    assert (got.gains[1:] > 0.1).all() and np.ptp(got.gains[1:]) < 0.05, np.round(got.gains, 3)
    wall = plane((-0.08, -0.1, 0.0), (-0.08, 0.1, 0.12), 0.003, axis=0)  # in front of view 1 (from -x)
    cloud = np.vstack([seen, wall])
    walled = shape_gains(cloud, np.arange(len(cloud)) < len(seen), views, CAM.K, CAM.width, CAM.height, s)
    assert walled.gains[1] < 0.2 * got.gains[1] and walled.gains[3] == pytest.approx(got.gains[3], abs=0.01)
    # A capsule along x: its axis, radius and centre from the upper half alone.
    rng = np.random.default_rng(0)
    t, a = rng.uniform(-0.07, 0.07, 3000), rng.uniform(0, np.pi, 3000)
    upper = np.column_stack([0.1 + t, 0.2 + 0.018 * np.cos(a), 0.02 + 0.018 * np.sin(a)])
    c, axis, radius, _ = fit_capsule(upper)
    assert (
        np.linalg.norm(c - [0.1, 0.2, 0.02]) < 1e-3
        and abs(axis[0]) > 0.999
        and radius == pytest.approx(0.018, abs=5e-4)
    )


def plane(lo, hi, spacing, axis):
    ranges = [np.arange(lo[i], hi[i] + 1e-9, spacing) if i != axis else np.array([lo[i]]) for i in range(3)]
    return np.stack(np.meshgrid(*ranges, indexing="ij"), axis=-1).reshape(-1, 3)
