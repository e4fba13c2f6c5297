"""The four trajectories of the picking loop over the C++ iLQR planner, with collision checks
against the workcell (fruitpack._core.MotionPlanner, assembled by fruitpack.motion)."""

import numpy as np
import pytest

from fruitpack import _core, paths
from fruitpack import motion_tracking as tracking
from fruitpack.motion import back_off_plan, make_motion_planner, motion_options, tcp_to_camera
from fruitpack.robot.ik import top_down_grasp_pose
from fruitpack.workcell import crate, tray, view_pose


@pytest.fixture(scope="module")
def planner():
    return make_motion_planner()


@pytest.fixture(scope="module")
def kin():
    return _core.RobotKinematics.from_file(str(paths.URDF_PATH))


def check_plan(plan, kin, targets, tol=1e-3):
    assert plan["feasible"], plan["reason"]
    assert plan["position_error"] < tol
    states = np.array(plan["states"])
    assert np.all(np.isfinite(states)) and np.all(np.isfinite(plan["controls"]))
    assert np.all(states >= kin.lower_limits) and np.all(states <= kin.upper_limits)
    assert np.all(np.abs(plan["controls"]) <= kin.velocity_limits)
    for step, T in zip(plan["keypoint_steps"], targets):
        if T is not None:
            err = np.linalg.norm(kin.forward(states[step])[:3, 3] - T[:3, 3])
            assert err < 0.005, f"keypoint at knot {step} missed by {err * 1000:.1f} mm"


def test_the_four_trajectories_of_a_pick(planner, kin, robot):
    opts = motion_options()
    view = planner.viewpoint(robot.ready_pose, view_pose("top"))
    assert view["feasible"], view["reason"]
    T_cam = kin.forward(view["states"][-1]) @ tcp_to_camera()
    assert np.linalg.norm(T_cam[:3, 3] - view_pose("top")[:3, 3]) < 1e-3
    cos = (np.trace(T_cam[:3, :3].T @ view_pose("top")[:3, :3]) - 1) / 2
    assert np.degrees(np.arccos(min(1.0, cos))) < 0.5

    grasp_pose = top_down_grasp_pose([0.45, -0.26, 0.05])
    grasp = planner.grasp(view["states"][-1], grasp_pose)
    check_plan(grasp, kin, [planner.back_off(grasp_pose), grasp_pose])
    assert grasp["keypoint_steps"] == list(opts.grasp_horizon) == [40, 100]
    assert len(grasp["states"]) == 101  # knots 0..100 at dt 0.05: 5 s

    cell = top_down_grasp_pose(tray().cell_center_world(1, 2) + [0, 0, 0.075])
    dispose = planner.dispose(grasp["states"][-1], grasp_pose, cell)
    carried = opts.carried_radius
    check_plan(dispose, kin, [planner.back_off(grasp_pose, carried), planner.back_off(cell, carried), cell])
    assert dispose["keypoint_steps"] == [45, 100, 200] and len(dispose["controls"]) == 200

    ret = planner.return_to_view(dispose["states"][-1], cell, view_pose("top"))
    assert ret["feasible"], ret["reason"]


def test_via_points_clear_the_crate_walls(planner):
    grasp_pose = top_down_grasp_pose([0.45, -0.26, 0.04])
    above = planner.back_off(grasp_pose)
    assert above[2, 3] >= motion_options().clearance_height - 1e-9
    np.testing.assert_allclose(above[:2, 3], grasp_pose[:2, 3])  # straight back along the approach


def test_a_grasp_whose_hand_hits_the_crate_wall_is_infeasible(planner, robot):
    view = planner.viewpoint(robot.ready_pose, view_pose("top"))
    plan = planner.grasp(view["states"][-1], top_down_grasp_pose([0.33, -0.26, 0.05]))
    assert not plan["feasible"]
    assert "crate/wall_xmin" in plan["reason"]


def test_the_approach_is_checked_at_the_opening_it_runs_with(planner, robot):
    """The loop opens the fingers to the grasp's width before the approach: fully open (80 mm)
    they would hit the crate wall 50 mm away across the closing direction, at 40 mm they clear it."""
    view = planner.viewpoint(robot.ready_pose, view_pose("top"))
    lo, _ = crate().inner_bounds()
    T = top_down_grasp_pose([0.45, lo[1] + 0.05, 0.08], closing_axis=(0.0, 1.0, 0.0))
    wide = planner.grasp(view["states"][-1], T)
    assert not wide["feasible"] and "finger" in wide["reason"] and "crate/wall_ymin" in wide["reason"]
    assert wide["reached"]  # SPEC's feasibility: the grasp was reached, the collision refused it
    narrow = planner.grasp(view["states"][-1], T, opening=0.04)
    assert narrow["feasible"], narrow["reason"]
    np.testing.assert_allclose(narrow["states"], wide["states"])  # the same plan, checked differently
    for bad in (0.2, -0.01, float("nan")):
        refused = planner.grasp(view["states"][-1], T, opening=bad)
        assert not refused["feasible"] and "gripper opening" in refused["reason"]


def test_the_dispose_is_checked_at_the_opening_that_carries_the_fruit(planner, robot):
    """Closed on a 35 mm fruit beside the crate wall, the fingers do not hit the wall on the lift
    as fully open ones would (the banana rows' dispose refusals)."""
    view = planner.viewpoint(robot.ready_pose, view_pose("top"))
    lo, _ = crate().inner_bounds()
    T = top_down_grasp_pose([0.45, lo[1] + 0.05, 0.08], closing_axis=(0.0, 1.0, 0.0))
    at_grasp = planner.grasp(view["states"][-1], T, opening=0.04)["states"][-1]
    cell = top_down_grasp_pose(tray().cell_center_world(1, 2) + [0, 0, 0.075])
    wide = planner.dispose(at_grasp, T, cell)
    assert not wide["feasible"] and wide["reason"].startswith("panda_rightfinger/finger hits crate/wall_ymin")
    held = planner.dispose(at_grasp, T, cell, opening=0.035)
    assert "finger" not in held["reason"], held["reason"]
    assert "gripper opening" in planner.dispose(at_grasp, T, cell, opening=0.09)["reason"]


def test_an_unreachable_target_is_reported_infeasible(planner, robot):
    plan = planner.grasp(robot.ready_pose, top_down_grasp_pose([1.3, 0.0, 0.1]))
    assert not plan["feasible"] and "exceeds" in plan["reason"]
    assert np.all(np.isfinite(plan["states"]))


def test_the_ready_pose_is_collision_free_and_the_table_is_not(planner, robot):
    assert planner.collision(robot.ready_pose) is None
    q = robot.ready_pose.copy()
    q[1] = 1.7  # shoulder forward and down: the TCP ends 2 cm under the table top
    q[3] = -0.1
    hit = planner.collision(q)
    assert hit is not None and hit[1] == "table"


def test_an_arm_stopped_against_the_crate_may_plan_its_way_out_but_not_further_in(planner, robot):
    """A trajectory aborted half way can leave the fingers touching a crate wall: a plan out
    of there is allowed to start in collision if it is free within escape_knots; one that
    stays in collision is still refused, past the escape."""
    view = planner.viewpoint(robot.ready_pose, view_pose("top"))
    into_wall = top_down_grasp_pose([0.33, -0.26, 0.05])
    states = np.array(planner.grasp(view["states"][-1], into_wall)["states"])
    first = next(k for k in range(len(states)) if planner.collision(states[k], 0.08) is not None)
    q = states[first + 3]
    assert planner.collision(q, 0.08)[1] == "crate/wall_xmin"
    out = planner.viewpoint(q, view_pose("top"))
    assert out["feasible"], out["reason"]
    stay = planner.grasp(q, into_wall)
    assert not stay["feasible"] and stay["collision"][0] >= motion_options().escape_knots
    opts = motion_options()
    opts.escape_knots = 0
    strict = make_motion_planner(opts).viewpoint(q, view_pose("top"))
    assert not strict["feasible"] and strict["collision"][0] == 0


def test_options_change_at_run_time_and_bad_ones_are_refused_with_a_reason(robot):
    """What the planner node's dynamic_reconfigure calls: new horizons take effect at the next
    plan; decreasing knots or a zero threshold are refused and the old values stay."""
    planner = make_motion_planner()
    view = planner.viewpoint(robot.ready_pose, view_pose("top"))
    o = planner.options()
    o.grasp_horizon = [50, 80]
    assert planner.set_options(o) == ""
    plan = planner.grasp(view["states"][-1], top_down_grasp_pose([0.45, -0.26, 0.05]))
    assert plan["feasible"] and plan["keypoint_steps"] == [50, 80] and len(plan["states"]) == 81
    bad = planner.options()
    bad.grasp_horizon = [80, 50]
    assert "increasing" in planner.set_options(bad)
    bad = planner.options()
    bad.feasibility_threshold = 0.0
    assert "threshold" in planner.set_options(bad)
    assert list(planner.options().grasp_horizon) == [50, 80] and planner.options().feasibility_threshold == 0.001


def _distance_from_segment(kin, states, a, b):
    """Largest TCP distance (m) from the segment a-b over the given knots and the midpoints between."""
    states = np.asarray(states)
    samples = np.concatenate([states, 0.5 * (states[1:] + states[:-1])])
    worst = 0.0
    for q in samples:
        p = kin.forward(q)[:3, 3]
        s = np.clip((p - a) @ (b - a) / ((b - a) @ (b - a)), 0.0, 1.0)
        worst = max(worst, float(np.linalg.norm(p - a - s * (b - a))))
    return worst


@pytest.mark.parametrize("straight", [True, False])
def test_approach_lift_descent_and_retreat_are_straight_lines(kin, robot, straight):
    """Along the gripper's z: the approach from the pre-grasp, the lift out of the pile, the
    descent into the cell and the retreat from it. The iLQR alone curves by several mm (a
    curving lift drags the fruit out of the fingers against its neighbours)."""
    opts = motion_options()
    opts.straight_segments = straight
    planner = make_motion_planner(opts)
    view = planner.viewpoint(robot.ready_pose, view_pose("top"))
    grasp_pose = top_down_grasp_pose([0.45, -0.26, 0.05])
    cell = top_down_grasp_pose(tray().cell_center_world(1, 2) + [0, 0, 0.075])
    g = planner.grasp(view["states"][-1], grasp_pose)
    d = planner.dispose(g["states"][-1], grasp_pose, cell)
    r = planner.return_to_view(d["states"][-1], cell, view_pose("top"))
    assert g["feasible"] and d["feasible"] and r["feasible"], (g["reason"], d["reason"], r["reason"])
    (h0, h1), (l0, l1, l2) = opts.grasp_horizon, opts.dispose_horizon
    grasp_at = kin.forward(g["states"][-1])[:3, 3]
    released = kin.forward(d["states"][-1])[:3, 3]
    lifted = grasp_at + planner.back_off(grasp_pose, opts.carried_radius)[:3, 3] - grasp_pose[:3, 3]
    above_cell = planner.back_off(cell, opts.carried_radius)[:3, 3]
    segments = {
        "approach": _distance_from_segment(
            kin, g["states"][h0 : h1 + 1], planner.back_off(grasp_pose)[:3, 3], grasp_pose[:3, 3]
        ),
        "lift": _distance_from_segment(kin, d["states"][0 : l0 + 1], grasp_at, lifted),
        "descent": _distance_from_segment(kin, d["states"][l1 : l2 + 1], above_cell, cell[:3, 3]),
        "retreat": _distance_from_segment(
            kin,
            r["states"][0 : opts.return_horizon[0] + 1],
            released,
            released + planner.back_off(cell)[:3, 3] - cell[:3, 3],
        ),
    }
    print({k: round(v * 1000, 2) for k, v in segments.items()})
    if straight:
        assert max(segments.values()) < 1e-3, segments
        assert d["line_deviation"] < 1e-3 and len(d["lines"]) == 2 and len(g["lines"]) == 1
    else:
        assert max(segments.values()) > 3e-3, segments  # what the straight lines remove


def test_the_held_fruit_is_checked_against_the_crate_after_the_lift(planner, kin, robot):
    """A dispose carries the fruit as a sphere about the TCP: the lift rises by its radius, and
    a hand passing just over a crate wall collides through the fruit it holds."""
    opts = motion_options()
    view = planner.viewpoint(robot.ready_pose, view_pose("top"))
    grasp_pose = top_down_grasp_pose([0.45, -0.26, 0.05])
    g = planner.grasp(view["states"][-1], grasp_pose)
    cell = top_down_grasp_pose(tray().cell_center_world(1, 2) + [0, 0, 0.075])
    d = planner.dispose(g["states"][-1], grasp_pose, cell)
    lift_end = kin.forward(d["states"][opts.dispose_horizon[0]])
    assert lift_end[2, 3] >= opts.clearance_height + opts.carried_radius - 1e-3
    # the TCP 3 cm over the rim of wall_ymax: the fingers clear it, a 45 mm fruit would not
    lo, hi = crate().inner_bounds()
    over_wall = top_down_grasp_pose([0.45, hi[1] + crate().wall / 2, hi[2] + 0.03])
    q = planner.grasp(view["states"][-1], over_wall)["states"][-1]
    assert np.linalg.norm(kin.forward(q)[:3, 3] - over_wall[:3, 3]) < 1e-3
    assert planner.collision(q, 0.08) is None
    assert planner.collision(q, 0.08, opts.carried_radius) == ("carried", "crate/wall_ymax")
    assert planner.collision(q, 0.08, 0.02) is None


def test_a_dispose_away_from_its_grasp_goes_through_the_back_off_without_a_lift_line(planner, robot):
    """Only a hand at its grasp (within start_tolerance) lifts straight from where it is; from
    elsewhere (here the top view, 0.4 m above) the plan passes the grasp's back-off instead."""
    view = planner.viewpoint(robot.ready_pose, view_pose("top"))
    grasp_pose = top_down_grasp_pose([0.45, -0.26, 0.12])
    cell = top_down_grasp_pose(tray().cell_center_world(2, 3) + [0, 0, 0.075])
    d = planner.dispose(view["states"][-1], grasp_pose, cell)
    assert d["feasible"], d["reason"]
    assert [(a, b) for a, b, _, _ in d["lines"]] == [tuple(motion_options().dispose_horizon[1:])]
    at_grasp = planner.dispose(planner.grasp(view["states"][-1], grasp_pose)["states"][-1], grasp_pose, cell)
    assert at_grasp["feasible"] and len(at_grasp["lines"]) == 2


def test_a_dispose_whose_lift_along_the_approach_fails_lifts_straight_up(planner, kin, robot):
    """A slightly tilted grasp at the crate's -y side (found by scanning random tilted grasps:
    7 of 94 reachable ones needed this): back along its approach, and straight up to the
    clearance height, the held fruit meets the crate on the way over; lifted higher, straight
    up, the dispose is feasible."""
    opts = motion_options()
    view = planner.viewpoint(robot.ready_pose, view_pose("top"))
    T = np.array(
        [
            [-0.471, -0.877, -0.094, 0.413],
            [-0.874, 0.479, -0.082, -0.307],
            [0.117, 0.043, -0.992, 0.077],
            [0.0, 0.0, 0.0, 1.0],
        ]
    )
    u, _, vt = np.linalg.svd(T[:3, :3])
    T[:3, :3] = u @ vt
    g = planner.grasp(view["states"][-1], T)
    assert g["feasible"], g["reason"]
    cell = top_down_grasp_pose(tray().cell_center_world(1, 2) + [0, 0, 0.075])
    d = planner.dispose(g["states"][-1], T, cell)
    check_plan(d, kin, [None, planner.back_off(cell, opts.carried_radius), cell])
    ((_, last, start, end),) = [line for line in d["lines"] if line[0] == 0]
    assert last == opts.dispose_horizon[0]
    assert np.allclose(end[:3, 3] - start[:3, 3], [0, 0, end[2, 3] - start[2, 3]], atol=1e-9)  # vertical
    assert end[2, 3] == pytest.approx(opts.clearance_height + opts.carried_radius + opts.z_offset, abs=1e-6)
    assert d["line_deviation"] < opts.line_tolerance


def test_the_controller_follows_the_straight_segments_and_retimed_plans_run_at_the_limits(kin, robot):
    """The smoothness cost keeps the plan's velocities from jumping at its via points, which the
    controller (acceleration- and jerk-limited) could only follow by cutting the corner into
    the approach. Retiming runs each plan on the same path in the shortest time within
    limit_fraction of the joint limits, the grasp's approach line at approach_speed, and the
    dispose's TCP within the held fruit's acceleration bound."""
    opts = motion_options()
    opts.retime = True  # off by default: SPEC's plans keep the thesis's horizons
    planned = motion_options()
    planned.retime = False
    thesis = motion_options()
    thesis.smoothness_weight, thesis.retime = 0.0, False
    limits = tracking.controller_limits(kin)
    grasp_pose = top_down_grasp_pose([0.45, -0.26, 0.05])
    cell = top_down_grasp_pose(tray().cell_center_world(1, 2) + [0, 0, 0.075])
    carried = 10.0  # m/s^2
    deviation, seconds, plans = {}, {}, {}
    for name, options in [("smooth", opts), ("planned", planned), ("thesis", thesis)]:
        p = make_motion_planner(options)
        view = p.viewpoint(robot.ready_pose, view_pose("top"))
        g = p.grasp(view["states"][-1], grasp_pose)
        d = p.dispose(g["states"][-1], grasp_pose, cell, 0.07, carried)
        assert g["feasible"] and d["feasible"], (g["reason"], d["reason"])
        for kind, plan in [("grasp", g), ("dispose", d)]:
            plans[name, kind] = plan
            samples, times = tracking.track(plan, limits)
            deviation[name, kind] = tracking.line_deviation(kin, plan, samples, times)
            seconds[name, kind] = times[-1]
            # where the TCP ended, against the plan's end (the joints may differ in the null space)
            ended = np.linalg.norm(kin.forward(samples[-1])[:3, 3] - kin.forward(plan["states"][-1])[:3, 3])
            assert ended < (0.05 if name == "thesis" else 0.002), (name, kind, ended)
    print({k: round(1000 * v, 1) for k, v in deviation.items()}, {k: round(v, 2) for k, v in seconds.items()})
    assert deviation["smooth", "grasp"] < 3e-3 and deviation["smooth", "dispose"] < 3e-3, deviation
    assert deviation["thesis", "grasp"] > 3 * deviation["smooth", "grasp"], deviation
    for kind in ("grasp", "dispose"):
        r, before = plans["smooth", kind], plans["planned", kind]
        assert r["retimed"] and not before["retimed"], r["retime_note"]
        assert r["dt"] <= opts.retime_dt + 1e-12 and before["dt"] == opts.dt
        # every knot within the fraction of the description's limits
        f = opts.limit_fraction + 1e-9
        assert r["peak_velocity"] <= f and r["peak_acceleration"] <= f and r["peak_jerk"] <= f, r
        assert np.max(np.abs(r["controls"]) / kin.velocity_limits) <= f
        # the same path: the retimed TCP stays on the polyline of the planned knots' TCP
        a = np.array([kin.forward(q)[:3, 3] for q in before["states"]])
        ab = np.diff(a, axis=0)
        off = []
        for q in r["states"]:
            p = kin.forward(q)[:3, 3]
            t = np.clip(np.sum((p - a[:-1]) * ab, axis=1) / np.maximum(np.sum(ab * ab, axis=1), 1e-12), 0, 1)
            off.append(np.min(np.linalg.norm(a[:-1] + t[:, None] * ab - p, axis=1)))
        assert max(off) < 0.001, max(off)
    # The approach line (pre-grasp to grasp) at approach_speed; the dispose's TCP within the bound.
    g = plans["smooth", "grasp"]
    ((first, last, _, _),) = g["lines"]
    tcp = np.array([kin.forward(q)[:3, 3] for q in g["states"][first : last + 1]])
    speed = np.linalg.norm(np.diff(tcp, axis=0), axis=1) / g["dt"]
    assert speed.max() <= 1.05 * opts.approach_speed, speed.max()
    assert plans["smooth", "dispose"]["peak_tcp_acceleration"] <= 1.05
    # The approach takes its 0.1 m at approach_speed (and no less); the dispose well under its 10 s.
    assert (last - first) * g["dt"] >= opts.z_offset / opts.approach_speed
    assert seconds["thesis", "dispose"] == pytest.approx(opts.dispose_horizon[-1] * opts.dt, abs=0.05)
    assert seconds["smooth", "dispose"] < 0.5 * seconds["thesis", "dispose"], seconds


def test_the_tracking_evaluation_compares_settings_on_the_same_grasps(tmp_path):
    result = tracking.evaluate(grasps=6, seed=3, out=tmp_path)
    thesis, ours, retimed = result["settings"]
    assert thesis["feasible"]["grasp"].endswith("of 6") and ours["feasible"]["grasp"].endswith("of 6")
    assert retimed["mean_duration_s"]["dispose"] < ours["mean_duration_s"]["dispose"] - 2.0, retimed
    # retimed plans keep every joint within the description's limits at every knot
    assert result["limit_violations"][retimed["setting"]] == {
        "velocity": 0,
        "acceleration": 0,
        "jerk": 0,
        "plans": retimed["limit_violations"]["plans"],
    }
    assert retimed["line_deviation_mm"]["grasp"]["p95"] < 3.0
    assert (tmp_path / "tracking.png").stat().st_size > 0
    rows = (tmp_path / "tracking.jsonl").read_text().splitlines()
    assert len(rows) >= 3 * 6


def test_a_push_comes_down_in_a_crate_corner_and_runs_straight_along_the_floor_with_the_fingers_closed(
    planner, kin, robot
):
    """The loop's nudge of an apple in the crate's corner (fruitpack.loop.nudge): down from above
    the corner to the apple's top, then 60 mm towards the middle, both straight. With the fingers
    closed they clear the walls that open ones would hit; into the wall, the push is refused."""
    from fruitpack.loop.nudge import push_pose

    opts = motion_options()
    view = planner.viewpoint(robot.ready_pose, view_pose("top"))
    lo, _ = crate().inner_bounds()
    u = np.array([1.0, 1.0]) / np.sqrt(2.0)
    touch = lo[:2] + 0.037 - 0.010 * u  # 10 mm corner-side of an apple's centre that touches both walls
    turned = np.diag([-1.0, -1.0, 1.0, 1.0])  # the wrist reaches this corner with the hand turned (Nudge.turned)
    start = push_pose([*touch, lo[2] + 0.072 + 0.020], u) @ turned  # fingertips 3 mm into its top
    end = push_pose([*(touch + 0.06 * u), lo[2] + 0.092], u) @ turned
    push = planner.push(view["states"][-1], start, end)
    check_plan(push, kin, [planner.back_off(start), start, end])
    assert push["keypoint_steps"] == list(opts.push_horizon) == [40, 60, 100]
    assert push["line_deviation"] < 1e-3 and len(push["lines"]) == 2
    states = np.array(push["states"])
    path = np.array([kin.forward(q)[:3, 3] for q in states[60:]])
    assert np.ptp(path[:, 2]) < 1e-3  # level along the floor
    # Fingers fully open at the same poses would reach into both walls.
    for q in states[60::10]:
        assert planner.collision(q, 1e-4, 0.0) is None
    assert planner.collision(states[60], 0.08, 0.0) is not None
    into_wall = planner.push(
        view["states"][-1],
        push_pose([lo[0] + 0.004, -0.26, lo[2] + 0.03], [1.0, 0.0]),
        push_pose([lo[0] + 0.064, -0.26, lo[2] + 0.03], [1.0, 0.0]),
    )
    assert not into_wall["feasible"] and "crate/wall_xmin" in into_wall["reason"], into_wall["reason"]


def test_a_dispose_places_the_fruit_down_between_its_cells_rims(planner, kin, robot):
    """The loop lets go with the fingertips just over the rims (LoopSettings.release_height),
    where the carried sphere would cut the cell's rims and plate: the sphere is checked up to
    above the cell, the descent into the cell with the hand and fingers only."""
    from fruitpack.loop.settings import LoopSettings

    opts = motion_options()
    view = planner.viewpoint(robot.ready_pose, view_pose("top"))
    grasp_pose = top_down_grasp_pose([0.45, -0.26, 0.05])
    g = planner.grasp(view["states"][-1], grasp_pose)
    height = LoopSettings.from_config({"fruit": "apple"}).release_height(0.07)
    assert height < opts.carried_radius  # the sphere about the TCP would reach into the plate
    cell = top_down_grasp_pose(tray().cell_center_world(1, 2) + [0, 0, height])
    d = planner.dispose(g["states"][-1], grasp_pose, cell, opening=0.07)
    check_plan(d, kin, [None, planner.back_off(cell, opts.carried_radius), cell])
    assert planner.collision(d["states"][-1], 0.07, opts.carried_radius)[0] == "carried"
    assert planner.collision(d["states"][-1], 0.08) is None  # the fingers open over the rims


def test_a_back_off_retraces_the_approach_from_where_it_stopped_by_the_distance_asked(planner, kin, robot):
    view = planner.viewpoint(robot.ready_pose, view_pose("top"))
    grasp_pose = top_down_grasp_pose([0.45, -0.26, 0.05])
    grasp = np.asarray(planner.grasp(view["states"][-1], grasp_pose)["states"])
    stop = 87.4  # on the straight approach, some way before the grasp
    back = back_off_plan(grasp, stop, 0.003, kin)
    tcp = np.array([kin.forward(q)[:3, 3] for q in back])
    lo = int(stop)
    start = grasp[lo] + 0.4 * (grasp[lo + 1] - grasp[lo])
    np.testing.assert_allclose(back[0], start)  # from where the arm stopped
    for q in back[1:-1]:  # then knot for knot of the plan, backwards, the last step cut short
        assert any(np.allclose(q, s) for s in grasp[: lo + 1])
    path = np.sum(np.linalg.norm(np.diff(tcp, axis=0), axis=1))
    assert path == pytest.approx(0.003, abs=2e-4)
    assert tcp[-1][2] > tcp[0][2] + 0.0025  # back up the top-down approach
    with pytest.raises(ValueError):
        back_off_plan(grasp, float("nan"), 0.003, kin)
    assert len(back_off_plan(grasp, 0.0, 0.003, kin)) == 1  # at the plan's start: nowhere to go back to
