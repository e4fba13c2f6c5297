"""The workcell's boxes (fruitpack::workcellBoxes through _core, the planner's and the grasp
filter's one derivation) follow a crate measured where it was put back: centre and yaw from
workcell.yaml's mapping, each wall turned with the crate about its centre."""

import copy

import numpy as np

from fruitpack.workcell import load_workcell, static_boxes


def test_a_turned_and_moved_crate_moves_its_floor_and_walls_and_nothing_else():
    wc = load_workcell()
    moved = copy.deepcopy(wc)
    c = moved["crate"]
    c["center"] = [c["center"][0] + 0.02, c["center"][1] - 0.015]
    c["yaw_deg"] = 3.0
    before = {n: (T, h) for n, T, h in static_boxes(cfg=wc)}
    after = {n: (T, h) for n, T, h in static_boxes(cfg=moved)}
    assert sorted(before) == sorted(after)
    yaw = np.radians(3.0)
    R = np.array([[np.cos(yaw), -np.sin(yaw)], [np.sin(yaw), np.cos(yaw)]])
    c0, c1 = np.array(wc["crate"]["center"]), np.array(c["center"])
    for name in before:
        (T0, h0), (T1, h1) = before[name], after[name]
        assert np.allclose(h0, h1), name  # the same sizes
        if not name.startswith("crate/"):
            assert np.allclose(T0, T1), name  # table and tray stay
            continue
        # the part's centre relative to the crate's, turned with it; its axes turned by the yaw
        assert np.allclose(T1[:2, 3], c1 + R @ (T0[:2, 3] - c0), atol=1e-9), name
        assert np.isclose(T1[2, 3], T0[2, 3]) and np.allclose(T1[:2, :2], R @ T0[:2, :2]), name
    # absent yaw_deg is the fixture's 0
    assert np.allclose(before["crate/wall_xmax"][0][:3, :3], np.eye(3))
