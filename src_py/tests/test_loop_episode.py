"""The loop's settings from fruitpack.yaml, the release pose, the held check, and an
episode's summary from attempts.jsonl and the recorder's truth (SPEC metrics)."""

import json

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from fruitpack.config import grip_for, load_config
from fruitpack.experiments.episode import metrics_table, read_jsonl, summarise_episode
from fruitpack.loop.settings import LoopSettings, is_held, pose_offset, release_pose, release_poses
from fruitpack.loop.steps import DEFAULT_LIMITS, State
from fruitpack.robot.ik import top_down_grasp_pose
from fruitpack.workcell import view_pose


def test_settings_come_from_fruitpack_yaml_with_overrides_and_checked_views():
    s = LoopSettings.from_config()
    cfg = load_config()["loop"]
    assert s.views == [load_config()["perception"]["initial_view"]] + cfg["views"]
    assert LoopSettings.from_config({"initial_view": "crate_far"}).views == ["crate_far", "crate_near"]
    assert (s.grip_force, s.grip_speed) == grip_for(cfg["fruit"])
    assert s.limits[State.CAPTURE] == DEFAULT_LIMITS[State.CAPTURE]
    peach = LoopSettings.from_config({"fruit": "peach", "limits": {"execute_dispose": {"timeout_s": 90}}})
    assert peach.grip_force < s.grip_force  # peaches bruise at 15 N: a softer grip
    assert peach.limits[State.EXECUTE_DISPOSE].timeout_s == 90
    assert s.recovery_view == cfg["recovery_view"] == "tray"
    assert LoopSettings.from_config({"recovery_view": ""}).recovery_view == ""
    with pytest.raises(ValueError, match="not in workcell.yaml"):
        LoopSettings.from_config({"views": ["top", "from_the_moon"]})
    with pytest.raises(ValueError, match="not in workcell.yaml"):
        LoopSettings.from_config({"recovery_view": "from_the_moon"})
    with pytest.raises(ValueError, match="unknown state"):
        LoopSettings.from_config({"limits": {"dance": {"timeout_s": 1}}})
    with pytest.raises(ValueError, match="no grip"):
        LoopSettings.from_config({"fruit": "durian"})


def test_a_camera_within_the_view_tolerances_is_at_the_view():
    s = LoopSettings.from_config({"view_position_tolerance": 0.005, "view_angle_tolerance": 2.0})
    view = view_pose("crate_near")
    assert s.at_view(view, view)
    moved = view.copy()
    moved[:3, 3] += [0.003, 0.0, -0.002]  # 3.6 mm
    assert pose_offset(moved, view)[0] == pytest.approx(np.hypot(0.003, 0.002))
    assert s.at_view(moved, view)
    moved[:3, 3] += [0.0, 0.003, 0.0]  # 4.7 mm
    assert s.at_view(moved, view) and not LoopSettings.from_config({"view_position_tolerance": 0.004}).at_view(
        moved, view
    )
    turned = view.copy()
    turned[:3, :3] = view[:3, :3] @ Rotation.from_euler("x", 2.5, degrees=True).as_matrix()
    assert pose_offset(turned, view)[1] == pytest.approx(2.5)
    assert not s.at_view(turned, view)
    assert LoopSettings.from_config({"view_angle_tolerance": 3.0}).at_view(turned, view)


def test_the_release_pose_points_down_over_the_cell_and_keeps_the_grasp_yaw():
    grasp = top_down_grasp_pose([0.4, -0.2, 0.05], closing_axis=(np.cos(0.7), np.sin(0.7), 0.0))
    tilted = grasp.copy()
    tilted[:3, :3] = tilted[:3, :3] @ np.array(
        [[1, 0, 0], [0, np.cos(0.4), -np.sin(0.4)], [0, np.sin(0.4), np.cos(0.4)]]
    )
    for g in (grasp, tilted):
        T = release_pose([0.45, 0.27, 0.01], g, 0.075)
        np.testing.assert_allclose(T[:3, 3], [0.45, 0.27, 0.085])
        np.testing.assert_allclose(T[:3, 2], [0, 0, -1], atol=1e-12)  # approach straight down
        assert np.isclose(np.linalg.det(T[:3, :3]), 1.0)
        yaw = np.arctan2(T[1, 1], T[0, 1])
        assert yaw == pytest.approx(0.7, abs=1e-9)  # the fingers close along the grasp's (horizontal) axis


def test_the_other_release_poses_turn_the_hand_about_the_vertical_and_nothing_else():
    grasp = top_down_grasp_pose([0.4, -0.2, 0.05], closing_axis=(np.cos(0.7), np.sin(0.7), 0.0))
    poses = release_poses([0.45, 0.27, 0.01], grasp, 0.075)
    np.testing.assert_array_equal(poses[0], release_pose([0.45, 0.27, 0.01], grasp, 0.075))
    yaws = []
    for T in poses:
        np.testing.assert_allclose(T[:3, 3], [0.45, 0.27, 0.085])
        np.testing.assert_allclose(T[:3, 2], [0, 0, -1], atol=1e-12)
        np.testing.assert_allclose(T[:3, :3].T @ T[:3, :3], np.eye(3), atol=1e-12)
        yaws.append(np.degrees(np.arctan2(T[1, 1], T[0, 1])))
    turned = [((y - yaws[0] + 180.0) % 360.0) - 180.0 for y in yaws[1:]]
    assert turned == pytest.approx([-180.0, 90.0, -90.0])


def test_held_means_the_fingers_stopped_between_closed_and_the_opening():
    assert is_held(0.068, 0.012, 0.08)
    assert not is_held(0.003, 0.012, 0.08)  # closed on nothing
    assert not is_held(0.0795, 0.012, 0.08)  # never met the fruit
    assert not is_held(float("nan"), 0.012, 0.08)


def _attempt(i, placed, closed=True, dropped=False, sim=40.0, calls=1):
    return {
        "index": i,
        "view": "top",
        "target": 1,
        "grasp_score": 0.8,
        "candidates_tried": 1,
        "held": placed or dropped,
        "placed": placed,
        "dropped": dropped,
        "cell": i if placed else None,
        "reason": "placed" if placed else "x",
        "grip_width": 0.07,
        "views_used": 1,
        "sim_time_s": sim,
        "wall_s": 50.0,
        "started_wall": 0.0,
        "perception_ms": 300.0,
        "closed": closed,
        "planner_calls": calls,
        "planner_reached": 1,
    }


def _fruit(i, location, cell, grip, impacts=(), left=True, bruise_energy=0.056):
    bruises = sum(e >= bruise_energy for e in impacts)
    return {
        "id": i,
        "kind": "apple",
        "location": location,
        "cell": cell,
        "max_grip_force": grip,
        "left_crate": left,
        "impacts": [{"speed": 0.5, "peak_force": 20.0, "energy": e} for e in impacts],
        "bruise_energy": bruise_energy,
        "bruise_events": bruises,
    }


def test_an_episode_summary_takes_clearance_and_damage_from_the_sim_truth(tmp_path):
    attempts = [
        _attempt(0, True),
        _attempt(1, False, closed=False, sim=10.0, calls=3),
        _attempt(2, False, dropped=True),
        _attempt(3, True),
    ]
    fruit = [
        _fruit(0, "tray", [0, 1], 10.2, impacts=[0.01]),
        _fruit(1, "tray", [0, 2], 10.4, impacts=[0.08, 0.002]),  # placed bruised
        _fruit(2, "crate", [-1, -1], 0.0, left=False),
        _fruit(3, "floor", [-1, -1], 9.8, impacts=[0.2, 0.03, 0.01]),
    ]  # dropped bruised
    path = tmp_path / "truth.jsonl"
    path.write_text(json.dumps({"event": "end", "fruit": fruit}) + "\n" + '{"event": "att')  # a line cut by a kill
    truth = read_jsonl(path)
    m = summarise_episode(attempts, truth, "apple", 4, 7, 321.0, {"unattempted_planner_calls": 2})
    assert m["trials"] == 3 and m["placed"] == 2 and m["dropped"] == 1
    assert m["success_rate"] == pytest.approx(2 / 3)
    assert m["placed_in_cells"] == 2 and m["clearance"] == pytest.approx(0.5) and m["cells_shared"] == 0
    assert m["left_in_crate"] == 1 and m["dropped_outside"] == 1
    assert m["grasp_feasibility"] == pytest.approx(4 / (1 + 3 + 1 + 1 + 2))
    assert m["cycle_time_s"] == pytest.approx((40 + 10 + 40 + 40) / 2)
    assert m["max_grip_force_n"] == pytest.approx(10.4)
    assert m["fruit_left_crate"] == 3 and m["impact_episodes"] == 6 and m["impacts"] == pytest.approx(2.0)
    assert m["bruise_events"] == 2 and m["bruised_placed"] == 1 and m["bruise_share"] == pytest.approx(0.5)
    assert m["bruise_share_ci95"][0] < 0.5 < m["bruise_share_ci95"][1]
    assert sorted(m["impact_energy_ratio"])[-1] == pytest.approx(0.2 / 0.056)
    assert m["scenes"] == [{"fruit": "apple", "count": 4, "seed": 7}] and m["wall_s"] == 321.0
    table = metrics_table(m)
    assert "clearance" in table and "50.0%" in table and "bruise events" in table


def test_a_release_with_the_cells_axis_closes_the_fingers_along_the_nearest_cell_diagonal():
    """Along a row or column the fingers would reach over the neighbouring cells' fruit."""
    grasp = np.eye(4)
    grasp[:3, :3] = np.column_stack([[0.2, -1, 0], [1, 0.2, 0], [0, 0, 1]]) / [np.hypot(1, 0.2), np.hypot(1, 0.2), 1]
    yaw = np.radians(3.0)  # a tray turned 3 deg
    x_cell = np.array([np.cos(yaw), np.sin(yaw), 0.0])
    T = release_pose([0.45, 0.27, 0.01], grasp, 0.043, x_cell)
    closing = T[:3, 1]
    assert np.degrees(np.arccos(abs(closing @ x_cell))) == pytest.approx(45.0, abs=1e-6)
    assert closing @ grasp[:3, 1] > 0.6  # the diagonal nearest the grasp's closing axis
    np.testing.assert_allclose(T[:3, 2], [0, 0, -1], atol=1e-12)
    others = release_poses([0.45, 0.27, 0.01], grasp, 0.043, x_cell)[1:]
    for P in others:  # the other three diagonals
        assert np.degrees(np.arccos(abs(P[:3, 1] @ x_cell))) == pytest.approx(45.0, abs=1e-6)
