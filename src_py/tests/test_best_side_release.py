"""Best side up at release (issue 33, unit tier): the hand turned about the fingertips' axis so
that the held fruit's best side (hand frame) points as near the sky as the turn's limit allows;
the cell's dispose tries the turned releases first and falls back to straight ones."""

import numpy as np
import pytest
from test_robot_cell import grasp_at, make_cell

from fruitpack.loop import io
from fruitpack.loop.settings import best_side_tilt, release_pose, tilted_about_fingers

SKY = np.array([0.0, 0.0, 1.0])


def sky_in_hand(T):
    return T[:3, :3].T @ SKY


@pytest.mark.parametrize("deg", [0.0, 20.0, -35.0, 45.0])
def test_a_side_within_the_limit_points_at_the_sky_after_the_turn(deg):
    a = np.radians(deg)
    up = np.array([np.sin(a), 0.0, -np.cos(a)])  # straight down, the sky is the hand's -z
    phi = best_side_tilt(up, np.radians(45.0))
    assert np.degrees(phi) == pytest.approx(deg, abs=1e-9)
    T = tilted_about_fingers(release_pose([0.45, 0.27, 0.0], grasp_at(), 0.05), phi)
    assert np.degrees(np.arccos(np.clip(sky_in_hand(T) @ up, -1, 1))) == pytest.approx(0.0, abs=1e-6)


def test_a_side_beyond_the_limit_gets_the_limit_and_the_fingers_axis_is_left_alone():
    up = np.array([1.0, 0.0, 0.2]) / np.hypot(1.0, 0.2)  # 101 deg round from the top
    phi = best_side_tilt(up, np.radians(45.0))
    assert np.degrees(phi) == pytest.approx(45.0)
    T0 = release_pose([0.45, 0.27, 0.0], grasp_at(), 0.05)
    T = tilted_about_fingers(T0, phi)
    assert np.allclose(T[:3, 1], T0[:3, 1]) and np.allclose(T[:3, 3], T0[:3, 3])  # fingers' axis, TCP kept
    # the side closer to the sky by the limit: 101 deg before, 56 deg after
    before = np.degrees(np.arccos(sky_in_hand(T0) @ up))
    after = np.degrees(np.arccos(sky_in_hand(T) @ up))
    assert before == pytest.approx(101.3, abs=0.1) and after == pytest.approx(before - 45.0, abs=1e-6)
    # a side along the fingers (under a pad) cannot be turned up this way: no turn
    assert best_side_tilt([0.0, 1.0, 0.0], np.radians(45.0)) == 0.0
    assert best_side_tilt([0.3, 0.0, -0.9], 0.0) == 0.0  # turning off


def test_the_dispose_tries_the_turned_releases_first_then_straight_ones():
    cell, fake = make_cell(best_side_max_tilt_deg=30.0)
    cell.grasp_world = grasp_at()
    cell.all_cells = {4: np.eye(4)}
    a = np.radians(25.0)
    cell.plan_dispose(4, (np.sin(a), 0.0, -np.cos(a)))
    _, targets, _ = fake.requests[-1]
    assert np.degrees(np.arccos(np.clip(targets[1][:3, 2] @ -SKY, -1, 1))) == pytest.approx(25.0, abs=1e-6)
    assert cell.release_tilt_deg == pytest.approx(25.0)
    # no turned release plans (4 yaws): the first straight one
    fake.requests.clear()
    fake.feasible = lambda kind, targets, k: k >= 4
    cell.plan_dispose(4, (np.sin(a), 0.0, -np.cos(a)))
    assert len(fake.requests) == 5 and cell.release_tilt_deg == 0.0
    assert np.allclose(fake.requests[-1][1][1][:3, 2], -SKY)
    # without a side to put up: straight down, one request
    fake.requests.clear()
    fake.feasible = lambda kind, targets, k: True
    cell.plan_dispose(4)
    assert len(fake.requests) == 1 and fake.requests[0][0] == io.DISPOSE
