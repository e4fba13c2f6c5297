"""Nudge candidates (fruitpack.loop.nudge) from clouds of apples seen from above: which fruit
lie against the crate's walls, where the closed fingers come down and where the push ends."""

import numpy as np
import pytest

from fruitpack.loop.nudge import NudgeSettings, nudges, nudges_in_view, push_pose
from fruitpack.workcell import crate

CRATE = crate()
LO, HI = CRATE.inner_bounds()
R = 0.036  # apple radius
TIP = 0.02  # fingertips below the TCP


def apple(x, y, z=None, n=400, seed=0):
    """The upper half of a sphere resting on the crate floor (what a camera above sees)."""
    z = LO[2] + R if z is None else z
    rng = np.random.default_rng(seed)
    v = rng.normal(size=(n, 3))
    v[:, 2] = np.abs(v[:, 2])
    v /= np.linalg.norm(v, axis=1, keepdims=True)
    return np.array([x, y, z]) + R * v


def cloud(*fruit):
    points = np.vstack(fruit)
    labels = np.concatenate([np.full(len(f), k + 1) for k, f in enumerate(fruit)])
    return points, labels


def test_a_fruit_in_a_corner_is_pushed_diagonally_out_from_its_top_on_the_corner_side():
    corner = apple(LO[0] + R + 0.001, LO[1] + R + 0.001)
    points, labels = cloud(corner, apple(0.45, -0.26, seed=1))  # the second one lies in the middle
    out = nudges(points, labels, CRATE, TIP)
    assert [n.target for n in out] == [1]
    n = out[0]
    assert n.walls == 2 and n.gap_mm == pytest.approx(1.0, abs=0.5)
    push = n.end[:3, 3] - n.start[:3, 3]
    np.testing.assert_allclose(push[:2] / np.linalg.norm(push[:2]), [2**-0.5, 2**-0.5], atol=1e-6)
    s = NudgeSettings()
    assert push[2] == pytest.approx(-(s.clearance + s.press))  # sinking along the push
    assert np.linalg.norm(push[:2]) == pytest.approx(s.distance)
    centre = np.array([LO[0] + R + 0.001, LO[1] + R + 0.001])
    touch = n.start[:2, 3]
    assert np.linalg.norm(touch - centre) == pytest.approx(0.010, abs=0.002)  # wall side of the centre
    assert np.all(touch < centre)
    # The fingertips land `clearance` over the fruit's top where they come down, 10 mm off its
    # centre, and end the push `press` below it.
    top = LO[2] + R + np.sqrt(R**2 - 0.010**2)
    assert n.start[2, 3] - TIP == pytest.approx(top + s.clearance, abs=0.002)
    assert n.end[2, 3] - TIP == pytest.approx(top - s.press, abs=0.002)
    # Pointing down, the closed fingers' axis along the push.
    np.testing.assert_allclose(n.start[:3, 2], [0, 0, -1], atol=1e-12)
    np.testing.assert_allclose(n.start[:3, 1], [2**-0.5, 2**-0.5, 0], atol=1e-6)
    assert np.linalg.det(n.start[:3, :3]) == pytest.approx(1.0)
    turned = n.turned()
    np.testing.assert_allclose(turned.start[:3, 1], -n.start[:3, 1])
    np.testing.assert_allclose(turned.start[:3, 3], n.start[:3, 3])
    assert np.linalg.det(turned.start[:3, :3]) == pytest.approx(1.0)


def test_corners_come_before_single_walls_and_closer_fruit_before_further():
    wall_far = apple(0.45, LO[1] + R + 0.010)
    wall_near = apple(0.40, HI[1] - R - 0.002, seed=2)
    corner = apple(HI[0] - R - 0.005, HI[1] - R - 0.005, seed=3)
    points, labels = cloud(wall_far, wall_near, corner)
    out = nudges(points, labels, CRATE, TIP)
    assert [n.target for n in out] == [3, 2, 1]
    assert [n.walls for n in out] == [2, 1, 1]
    np.testing.assert_allclose(out[1].start[:3, 1], [0, -1, 0], atol=1e-9)  # away from the y-max wall


def test_a_push_stops_short_of_the_far_walls():
    # Against the x-min wall of a crate only 0.36 m long: a 0.5 m push ends 30 mm from the x-max wall.
    points, labels = cloud(apple(LO[0] + R, -0.26))
    n = nudges(points, labels, CRATE, TIP, NudgeSettings(distance=0.5))[0]
    assert n.end[0, 3] == pytest.approx(HI[0] - 0.03)


def test_fruit_away_from_the_walls_in_the_tray_or_with_few_points_are_not_nudged():
    tray_fruit = apple(0.45, 0.27)
    sparse = apple(LO[0] + R, -0.26, n=10)
    middle = apple(0.45, -0.26)
    points, labels = cloud(tray_fruit, sparse, middle)
    assert nudges(points, labels, CRATE, TIP) == []
    with pytest.raises(ValueError, match="3 points but 2 labels"):
        nudges(np.zeros((3, 3)), np.zeros(2), CRATE, TIP)


def test_a_fruit_wedged_between_opposite_walls_is_not_pushed():
    narrow = NudgeSettings(wall_gap=0.2)  # every wall counts as touched
    points, labels = cloud(apple(0.45, -0.26))
    assert nudges(points, labels, CRATE, TIP, narrow) == []


def test_nudges_in_view_reads_the_instance_image_at_each_points_pixel():
    """The same corner apple seen by a camera 0.5 m above it: the candidate matches the one from
    world points."""
    K = np.array([[600.0, 0, 320], [0, 600.0, 240], [0, 0, 1]])
    T_world_cam = push_pose([LO[0] + 0.06, LO[1] + 0.06, 0.55], [1.0, 0.0])  # z down: a camera looking down
    world = apple(LO[0] + R + 0.001, LO[1] + R + 0.001)
    cam = (world - T_world_cam[:3, 3]) @ T_world_cam[:3, :3]
    uv = np.round(cam[:, :2] / cam[:, 2:] * [K[0, 0], K[1, 1]] + K[:2, 2]).astype(int)
    instances = np.zeros((480, 640), np.uint8)
    instances[uv[:, 1], uv[:, 0]] = 7
    seen = nudges_in_view(cam, instances, K, T_world_cam, CRATE, TIP)
    direct = nudges(world, np.full(len(world), 7), CRATE, TIP)
    assert [n.target for n in seen] == [7]
    np.testing.assert_allclose(seen[0].start, direct[0].start, atol=1e-9)


def test_a_fruit_a_nudge_left_in_its_corner_is_pushed_away_from_one_wall_then_the_other():
    centre = (LO[0] + R + 0.001, LO[1] + R + 0.001)
    points, labels = cloud(apple(*centre))
    first = nudges(points, labels, CRATE, TIP)[0]
    second = nudges(points, labels, CRATE, TIP, earlier=[first])[0]
    third = nudges(points, labels, CRATE, TIP, earlier=[first, second.turned()])[0]
    assert (first.tries, second.tries, third.tries) == (0, 1, 2)
    # Away from the x-min wall first: 0.36 m of crate ahead along x, 0.27 m along y.
    np.testing.assert_allclose(second.start[:3, 1], [1, 0, 0], atol=1e-9)
    np.testing.assert_allclose(third.start[:3, 1], [0, 1, 0], atol=1e-9)
    np.testing.assert_allclose(second.start[:2, 3], [centre[0] - 0.010, centre[1]], atol=0.002)
    assert np.linalg.norm(second.end[:2, 3] - second.start[:2, 3]) == pytest.approx(NudgeSettings().distance)
    # Every way tried: nothing is left to nudge there.
    assert nudges(points, labels, CRATE, TIP, earlier=[first, second, third]) == []
    # A fruit that moved on (more than same_fruit) is a new start.
    moved = cloud(apple(centre[0] + 0.025, centre[1]))
    assert nudges(*moved, CRATE, TIP, earlier=[first])[0].tries == 0


def test_fruit_not_yet_pushed_come_before_one_a_nudge_left_in_place():
    stuck = apple(LO[0] + R + 0.001, LO[1] + R + 0.001)
    wall = apple(0.45, HI[1] - R - 0.005, seed=4)
    points, labels = cloud(stuck, wall)
    first = nudges(points, labels, CRATE, TIP)
    assert [n.target for n in first] == [1, 2]  # the corner first
    again = nudges(points, labels, CRATE, TIP, earlier=first[:1])
    assert [(n.target, n.tries) for n in again] == [(2, 0), (1, 1)]
    # Off a single wall: the same push twice, then nothing.
    on_wall = [n for n in again if n.target == 2]
    twice = nudges(points, labels, CRATE, TIP, earlier=[first[0]] + on_wall * 2)
    assert [(n.target, n.tries) for n in twice] == [(1, 1)]
