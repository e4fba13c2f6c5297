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


def test_the_reject_bin_is_an_open_box_round_its_inside_and_absent_without_one():
    from fruitpack.workcell import reject_bin_bounds

    wc = load_workcell()
    boxes = {n: (T, h) for n, T, h in static_boxes(cfg=wc)}
    lo, hi = reject_bin_bounds(wc)
    # the floor's top is the inside's bottom; each wall's inner face is the inside's side
    T, h = boxes["reject_bin/floor"]
    assert np.isclose(T[2, 3] + h[2], lo[2])
    for name, axis, side, bound in (
        ("wall_xmin", 0, +1, lo[0]),
        ("wall_xmax", 0, -1, hi[0]),
        ("wall_ymin", 1, +1, lo[1]),
        ("wall_ymax", 1, -1, hi[1]),
    ):
        T, h = boxes[f"reject_bin/{name}"]
        assert np.isclose(T[axis, 3] + side * h[axis], bound), name
        assert np.isclose(T[2, 3] + h[2], hi[2]), name  # the walls' top is the inside's top
    # the bin stands clear of the tray's footprint
    T, h = boxes["tray"]
    assert lo[1] - (T[1, 3] + h[1]) > 0.03
    # a fruit lying in it is in it; one on the tray, or over the bin well above its rim, is not
    from fruitpack.workcell import in_reject_bin

    middle = (lo + hi) / 2
    assert in_reject_bin(middle, (lo, hi)) and not in_reject_bin(middle + [0, 0, 0.2], (lo, hi))
    assert not in_reject_bin([T[0, 3], T[1, 3], 0.05], (lo, hi))
    # a workcell without one has no bin boxes
    plain = {k: v for k, v in copy.deepcopy(wc).items() if k != "reject_bin"}
    assert not [n for n, _, _ in static_boxes(cfg=plain) if n.startswith("reject_bin/")]
    assert reject_bin_bounds(plain) is None
