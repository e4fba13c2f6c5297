"""Grasp selection (thesis 3.3): the under-table filter, body-collision removal and the
modified score, on constructed candidates and clouds; the scorer's binding against NumPy."""

import numpy as np
import pytest

from fruitpack import _core
from fruitpack.grasping.candidates import GraspSet, frame_from_axes
from fruitpack.grasping.scoring import gripper_geometry, make_scorer, modified_scores, roll_pitch_from_straight_down
from fruitpack.grasping.scoring import select as select_with
from fruitpack.grasping.settings import GraspingSettings

SETTINGS = GraspingSettings.from_config()
BACK = SETTINGS.selection.approach_back
# select's keyword names here -> SelectionSettings fields
RENAMED = {"workcell_filter": "remove_workcell_collisions", "a": "score_weight_a", "b": "score_weight_b"}


def select(grasps, points, target, T_world_cam, modified_score=True, in_workcell=None, **changes):
    """scoring.select with fruitpack.yaml's selection settings, the named ones changed."""
    settings = SETTINGS.changed(**{RENAMED.get(k, k): v for k, v in changes.items()}).selection
    return select_with(
        grasps, points, target, T_world_cam, settings, modified_score=modified_score, in_workcell=in_workcell
    )


# A camera looking straight down from 0.5 m: optical z = world -z, x = world -y.
T_WORLD_CAM = np.eye(4)
T_WORLD_CAM[:3, :3] = np.array([[0.0, -1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])
T_WORLD_CAM[:3, 3] = [0.4, 0.0, 0.5]


def grasp_at(position, approach=(0, 0, 1), closing=(0, 1, 0)):
    return frame_from_axes(np.array(approach, float), np.array(closing, float), np.array(position, float))[0]


def test_grasps_from_under_the_table_are_dropped():
    down = grasp_at([0, 0, 0.45])  # camera +z = world down
    up = grasp_at([0.1, 0, 0.45], approach=(0, 0, -1))
    sideways = grasp_at([0.2, 0, 0.45], approach=(1, 0, 0))  # horizontal in world: rejected (SPEC)
    tilted = grasp_at([0.3, 0, 0.45], approach=(np.sin(1.2), 0, np.cos(1.2)))  # 69 deg from down: kept
    grasps = GraspSet([down, up, sideways, tilted], [0.06] * 4, [0.9, 0.95, 0.8, 0.7])
    sel = select(grasps, np.zeros((0, 3)), None, T_WORLD_CAM, workcell_filter=False)
    assert sel.removed_under_table == 2 and len(sel.grasps) == 2
    np.testing.assert_allclose(sel.original_scores, [0.9, 0.7])
    R = np.einsum("ij,njk->nik", T_WORLD_CAM[:3, :3], grasps.poses[:, :3, :3])
    roll, pitch = roll_pitch_from_straight_down(R)
    assert abs(roll[0]) < 1e-9 and abs(pitch[0]) < 1e-9
    assert np.degrees(np.hypot(roll[3], pitch[3])) == pytest.approx(np.degrees(1.2), abs=0.01)
    assert abs(roll[1]) > np.pi / 2 or abs(pitch[1]) > np.pi / 2
    off = select(grasps, np.zeros((0, 3)), None, T_WORLD_CAM, under_table_filter=False, workcell_filter=False)
    assert len(off.grasps) == 4


def test_body_collisions_are_removed_and_the_score_punishes_fingers_and_collateral():
    tcp = gripper_geometry().tcp_z()
    a, b, c = grasp_at([0, 0, 0.40]), grasp_at([0.2, 0, 0.40]), grasp_at([-0.2, 0, 0.40])
    points = np.array(
        [
            [0.0, 0.0, 0.40 - tcp + 0.03],  # inside grasp a's hand body
            [0.2, 0.035, 0.40],  # in grasp b's finger (opening 0.06)
            [0.2, 0.036, 0.40],
            [-0.2, 0.0, 0.40],  # between grasp c's pads, not the target
        ],
        np.float32,
    )
    target = np.array([0, 0, 0, 0], np.uint8)
    grasps = GraspSet([a, b, c], [0.06] * 3, [0.99, 0.9, 0.8])
    sel = select(grasps, points, target, T_WORLD_CAM, workcell_filter=False, max_pad_rise=np.inf)
    assert sel.removed_body_collision == 1
    assert sel.counts.tolist() == [[0, 2, 0], [0, 0, 1]]
    expected = [0.9 / (1 + 0.25 * np.log(3)), 0.8 / (1 + 5 * np.log(2))]
    np.testing.assert_allclose(sel.grasps.scores, expected)
    # As the target's own point, c's point is no collateral: c scores its full 0.8 and wins.
    target[3] = 1
    sel = select(grasps, points, target, T_WORLD_CAM, workcell_filter=False, max_pad_rise=np.inf)
    np.testing.assert_allclose(sel.grasps.scores, [0.8, expected[0]])
    # The ablation: the generator's score, body collisions still removed.
    sel = select(grasps, points, None, T_WORLD_CAM, modified_score=False, workcell_filter=False)
    np.testing.assert_allclose(sel.grasps.scores, [0.9, 0.8])


def test_grasps_into_the_crate_walls_are_dropped():
    from fruitpack.workcell import crate

    lo, hi = crate().inner_bounds()
    centre = (lo + hi) / 2
    T_world_cam = np.eye(4)
    T_world_cam[:3, :3] = np.diag([1.0, -1.0, -1.0])  # looking straight down
    T_world_cam[:3, 3] = [centre[0], centre[1], 0.6]

    def down_at(x, y, z, closing):  # world position and closing axis -> camera-frame pose
        T = frame_from_axes(np.array([0.0, 0.0, -1.0]), np.array(closing, float), np.array([x, y, z]))[0]
        return np.linalg.inv(T_world_cam) @ T

    fits = down_at(centre[0], centre[1], lo[2] + 0.04, [-1, 0, 0])  # hand along the crate's long side
    off = (hi[1] - lo[1]) / 2 - 0.102 + 0.02  # the 0.204 m hand across the crate, 2 cm into the +y wall
    across = down_at(centre[0], centre[1] + off, lo[2] + 0.04, [0, 1, 0])
    high = down_at(centre[0], centre[1], hi[2] + 0.12, [0, 1, 0])  # above the rim: nothing to hit
    grasps = GraspSet([fits, across, high], [0.07] * 3, [0.5, 0.9, 0.4])
    sel = select(grasps, np.zeros((0, 3)), None, T_world_cam)
    assert sel.removed_workcell == 1
    np.testing.assert_allclose(sel.original_scores, [0.5, 0.4])
    # a mask already computed (back_off_from_workcell's) is taken as it is, not recomputed
    known = select(grasps, np.zeros((0, 3)), None, T_world_cam, in_workcell=np.array([True, False, False]))
    assert known.removed_workcell == 1
    np.testing.assert_allclose(known.original_scores, [0.9, 0.4])


def test_modified_score_formula():
    s = modified_scores(np.array([1.0, 1.0, 0.5]), np.array([0, 10, 0]), np.array([0, 0, 3]), 0.25, 5.0)
    np.testing.assert_allclose(s, [1.0, 1 / (1 + 0.25 * np.log(11)), 0.5 / (1 + 5 * np.log(4))])


def test_the_scorer_binding_matches_numpy_on_a_random_cloud():
    rng = np.random.default_rng(0)
    points = rng.uniform(-0.15, 0.15, (5000, 3)).astype(np.float32)
    target = (np.linalg.norm(points, axis=1) < 0.04).astype(np.uint8)
    poses = np.stack([grasp_at(rng.uniform(-0.05, 0.05, 3), rng.normal(size=3), rng.normal(size=3)) for _ in range(30)])
    openings = rng.uniform(0.02, 0.08, 30)
    counts = make_scorer().score(poses, openings, points, target)
    g = gripper_geometry()
    mismatches = 0
    for k in range(30):
        boxes = _core.gripper_boxes(g, openings[k])
        q = (points.astype(np.float64) - poses[k, :3, 3]) @ poses[k, :3, :3]

        def inside(box, q=q):
            return np.all(np.abs(q - box.center) <= box.size / 2, axis=1)

        ref = [
            np.any([inside(bx) for bx in boxes.body], axis=0).sum(),
            np.any([inside(bx) for bx in boxes.fingers], axis=0).sum(),
            (inside(boxes.closing) & (target == 0)).sum(),
        ]
        mismatches += int(np.abs(np.array(ref) - counts[k]).sum())
    assert counts.sum() > 100
    assert mismatches <= 1  # float32 against float64 at a box face, at most
    with pytest.raises(ValueError):
        make_scorer().score(poses, openings[:3], points, target)


def test_back_off_moves_only_grasps_in_the_workcell_and_only_as_far_as_needed():
    from fruitpack.grasping.candidates import GraspSet
    from fruitpack.grasping.scoring import back_off_from_workcell, workcell_hits
    from fruitpack.workcell import crate

    lo, hi = crate().inner_bounds()
    centre = (lo + hi) / 2
    down = np.eye(4)
    down[:3, :3] = np.diag([1.0, -1.0, -1.0])
    poses = np.tile(down, (3, 1, 1))
    poses[0, :3, 3] = [centre[0], centre[1], lo[2] + 0.017]  # tips 3 mm into the floor
    poses[1, :3, 3] = [centre[0], centre[1], lo[2] + 0.050]  # clear
    poses[2, :3, 3] = [lo[0] - 0.01, centre[1], lo[2] + 0.050]  # in the wall: no back-off along z clears it
    grasps = GraspSet(poses, np.full(3, 0.04), np.array([0.9, 0.8, 0.7]))
    assert workcell_hits(grasps.poses, grasps.widths, BACK).tolist() == [True, False, True]

    moved, n, still_in = back_off_from_workcell(grasps, np.eye(4), 0.02, BACK)
    assert n == 1
    dz = moved.poses[:, 2, 3] - grasps.poses[:, 2, 3]
    assert dz[0] == pytest.approx(0.005) or dz[0] == pytest.approx(0.010)  # the first 5 mm step clear of it
    assert dz[1] == 0.0 and dz[2] == 0.0
    assert workcell_hits(moved.poses, moved.widths, BACK).tolist() == [False, False, True]
    assert still_in.tolist() == [False, False, True]
    assert np.array_equal(moved.scores, grasps.scores)
    assert back_off_from_workcell(grasps, np.eye(4), 0.0, BACK)[1:] == (0, None)


def test_a_grasp_whose_finger_is_full_of_points_is_removed_with_the_body_collisions():
    """A finger with more than grasping.max_finger_points (10) scene points inside would come
    down on a fruit: removed where the thesis only scores it; at 10 it is scored as before."""
    rng = np.random.default_rng(0)
    full, grazed = grasp_at([0.0, 0.0, 0.40]), grasp_at([0.2, 0.0, 0.40])
    in_finger = np.array([0.0, 0.036, 0.40]) + rng.uniform(-0.002, 0.002, (11, 3))
    grazing = np.array([0.2, 0.036, 0.40]) + rng.uniform(-0.002, 0.002, (10, 3))
    points = np.vstack([in_finger, grazing]).astype(np.float32)
    target = np.zeros(len(points), np.uint8)
    grasps = GraspSet([full, grazed], [0.06, 0.06], [0.9, 0.8])
    sel = select(grasps, points, target, T_WORLD_CAM, workcell_filter=False, max_pad_rise=np.inf)
    assert sel.removed_body_collision == 1 and sel.counts.tolist() == [[0, 10, 0]]
    np.testing.assert_allclose(sel.grasps.scores, [0.8 / (1 + 0.25 * np.log(11))])
    thesis = select(grasps, points, target, T_WORLD_CAM, workcell_filter=False, max_finger_points=-1)
    assert thesis.removed_body_collision == 0 and thesis.counts[:, 1].tolist() == [11, 10]
    off = select(grasps, points, target, T_WORLD_CAM, workcell_filter=False, remove_body_collisions=False)
    assert len(off.grasps) == 2  # the collision-check-off ablation keeps both


def _sphere(centre, radius, n=4000, seed=0):
    """Points on a sphere's upper half (what a camera above sees), world frame."""
    rng = np.random.default_rng(seed)
    v = rng.normal(size=(n, 3))
    v /= np.linalg.norm(v, axis=1, keepdims=True)
    v[:, 2] = np.abs(v[:, 2])
    return np.asarray(centre, float) + radius * v


def test_a_clear_grasp_goes_deeper_until_its_hand_or_a_finger_meets_the_cloud():
    from fruitpack.grasping.scoring import deepen
    from fruitpack.robot.ik import top_down_grasp_pose
    from fruitpack.workcell import crate

    c = crate()
    centre = np.array([c.center_xy[0], c.center_xy[1], c.floor_z + 0.10])
    r = 0.037  # an apple
    scorer = make_scorer()

    def count(grasps, points, flags):
        return scorer.score(grasps.poses, grasps.widths, points.astype(np.float32), flags.astype(np.uint8))

    def one(points, start_above_centre, width=0.074):
        T = top_down_grasp_pose(centre + [0, 0, start_above_centre], closing_axis=(0.0, 1.0, 0.0))
        g = GraspSet([T], [width], [0.9])
        out, depth = deepen(g, points, np.ones(len(points), bool), np.eye(4), 0.015, count, 10, BACK)
        moved = out.poses[0, :3, 3] - T[:3, 3]
        np.testing.assert_allclose(moved, [0.0, 0.0, -depth[0]], atol=1e-12)  # along its own approach
        return depth[0]

    apple = _sphere(centre, r)
    # Set 20 mm above the centre, the pads close above the widest section: 15 mm deeper is clear.
    assert one(apple, 0.020) == pytest.approx(0.015)
    # A fruit whose top is 52 mm over `centre`: the palm, 43 mm over the TCP, stops a grasp set
    # 20 mm over the centre after 10 mm, and one set 10 mm over it at once.
    big = _sphere(centre + [0, 0, 0.015], r)
    assert one(big, 0.020) == pytest.approx(0.010)
    assert one(big, 0.010) == pytest.approx(0.0)
    # A neighbour's top under a finger's path: the finger meets it before 15 mm.
    neighbour = _sphere(centre + [0, 0.075, -0.045], r, seed=1)
    assert one(np.vstack([apple, neighbour]), 0.020) < 0.015
    # Nothing deeper where the first step already fails, and off at 0.
    T = top_down_grasp_pose(centre + [0, 0, 0.02], closing_axis=(0.0, 1.0, 0.0))
    out, depth = deepen(
        GraspSet([T], [0.074], [0.9]), apple, np.ones(len(apple), bool), np.eye(4), 0.0, count, 10, BACK
    )
    assert depth[0] == 0.0 and np.allclose(out.poses[0], T)


def test_grasps_whose_pads_end_above_the_fruits_widest_section_are_removed():
    from fruitpack.grasping.scoring import pad_rise
    from fruitpack.robot.ik import top_down_grasp_pose

    centre, r = np.array([0.4, -0.25, 0.10]), 0.037
    apple = _sphere(centre, r, n=6000)
    pad = gripper_geometry().pad_length
    # A top-down grasp dz over the centre: its pads' lower edges end dz - pad/2 over the equator.
    poses = np.array(
        [top_down_grasp_pose(centre + [0, 0, dz], closing_axis=(0.0, 1.0, 0.0)) for dz in (0.0, 0.010, 0.020, 0.026)]
    )
    rise = pad_rise(poses, apple, pad)
    np.testing.assert_allclose(rise, [-0.020, -0.010, 0.0, 0.006], atol=0.0015)
    # A banana lying across the closing axis (a cylinder along x, radius 17 mm): only the points
    # between the pads count, so its length does not count as width; its section is at mid-height.
    x = np.random.default_rng(3).uniform(-0.08, 0.08, 4000)
    a = np.random.default_rng(4).uniform(0, np.pi, 4000)
    banana = np.column_stack([centre[0] + x, centre[1] + 0.017 * np.cos(a), centre[2] + 0.017 * np.sin(a)])
    across = top_down_grasp_pose(centre + [0, 0, 0.008], closing_axis=(0.0, 1.0, 0.0))
    assert pad_rise(across[None], banana, pad)[0] == pytest.approx(-0.012, abs=0.0015)
    # In selection: removed over max_pad_rise (3 mm), counted apart.
    grasps = GraspSet(poses, [0.074] * 4, [0.9, 0.8, 0.7, 0.95])
    target = np.ones(len(apple), np.uint8)
    sel = select(
        grasps, apple, target, np.eye(4), workcell_filter=False, remove_body_collisions=False, max_pad_rise=0.003
    )
    assert sel.removed_high == 1 and len(sel.grasps) == 3
    np.testing.assert_allclose(sel.original_scores, [0.9, 0.8, 0.7])
