"""The cell's policy between the loop and the robot (fruitpack.loop.robot_cell) against a fake
CellIO, with the real kinematics: a blocked approach, the back-off from a contact, reflexes, a
dispose planned again from where it stopped, release yaws, guarded goals, the grid's cells."""

import numpy as np
import pytest

from fruitpack import _core, paths
from fruitpack.loop import io
from fruitpack.loop.errors import DependencyDown, ReflexStop, StepFailed
from fruitpack.loop.reflex import REFLEX_MODE, ReflexWatch
from fruitpack.loop.robot_cell import CellGeometry, RobotCell
from fruitpack.loop.settings import LoopSettings
from fruitpack.robot.params import load_gripper_params
from fruitpack.workcell import crate, tray, view_pose

KIN = _core.RobotKinematics.from_file(str(paths.URDF_PATH))
Q_READY = np.array([0.0, -0.3, 0.0, -2.2, 0.0, 1.9, 0.785])


def straight_down_states(n=21, depth=0.08):
    """Joint states of a short vertical approach (resolved rates on the real kinematics)."""
    states = [Q_READY.copy()]
    for _ in range(n - 1):
        q = states[-1]
        J = KIN.jacobian(q)[:3]
        states.append(q + np.linalg.pinv(J) @ np.array([0.0, 0.0, -depth / (n - 1)]))
    return np.array(states)


class FakeIO(io.CellIO):
    def __init__(self):
        self.t = 0.0
        self.requests, self.runs, self.state_runs, self.finger_moves, self.carried = [], [], [], [], []
        self.feasible = lambda kind, targets, k: True  # k: the request's index
        self.motion = lambda plan, k: io.Motion(True)
        self.tcp = np.eye(4)
        self.width = 0.07
        self.reflex = ReflexWatch()
        self.recoveries = 0
        self.grid = None
        self.carry = None  # [(t, width, force_world, tcp_z)] a watched run feeds its watch
        self.force = None
        self.watched = []

    def now(self):
        return self.t

    def sleep(self, seconds):
        self.t += seconds

    def require(self, names=None):
        pass

    def plan(self, kind, targets, opening=0.0, carried_acceleration=0.0):
        k = len(self.requests)
        self.requests.append((kind, [np.array(T) for T in targets], opening))
        self.carried.append(carried_acceleration)
        ok = self.feasible(kind, targets, k)
        return io.Planned(
            ok, "" if ok else "in collision with the crate", ok, straight_down_states(), 0.05, descent_knot=12
        )

    def run(self, plan, timeout_s, stop_force=0.0, stop_from_knot=0, watch=None):
        self.runs.append((plan, timeout_s, stop_force, stop_from_knot))
        self.watched.append(watch is not None)
        if watch is not None and self.carry is not None:
            # the carry as the cell would measure it, sample by sample at the watch's period
            for t, width, force, z in self.carry:
                self.t, self.width, self.force = t, width, np.asarray(force, float)
                self.tcp = self.tcp.copy()
                self.tcp[2, 3] = z
                reason = watch()
                if reason:
                    self.watch_stopped_at = t
                    return io.Motion(False, "preempted", watched=reason)
        self.t += plan.duration
        return self.motion(plan, len(self.runs) - 1)

    def hand_force_world(self):
        return self.force

    def run_states(self, states, dt, timeout_s):
        self.state_runs.append((np.array(states), dt))
        return io.Motion(True)

    def error_recovery(self, timeout_s):
        self.recoveries += 1
        self.reflex.update(2)  # idle: out of REFLEX
        return True

    def move_fingers(self, width, speed):
        self.finger_moves.append(width)
        return True, ""

    def finger_width(self):
        return self.width

    def hand_pose(self, frame):
        self.t += 0.01
        return self.tcp.copy(), self.t

    def grid_after(self, t):
        return self.grid


def make_cell(**overrides):
    s = LoopSettings.from_config(overrides)
    g = load_gripper_params()
    views = {v: view_pose(v) for v in set(s.views) | {s.grid_view, s.recovery_view or s.grid_view}}
    fake = FakeIO()
    return RobotCell(fake, s, CellGeometry(views, tray(), crate(), g.max_opening, g.fingertip_below_tcp), KIN), fake


def grasp_at(z=0.10):
    T = np.diag([1.0, -1.0, -1.0, 1.0])  # approach straight down
    T[:3, 3] = [0.5, 0.0, z]
    return T


def planned_grasp(cell, T):
    from fruitpack.loop.cell import Grasp

    return cell.plan_grasp(Grasp(0, 0.9, (T, 0.08), T[:3, 3]))


def test_an_approach_ending_past_the_allowed_error_is_blocked_and_one_within_it_closes_there():
    cell, fake = make_cell(max_approach_error=0.015, contact_back_off=0.0)
    T = grasp_at()
    plan = planned_grasp(cell, T)
    fake.tcp = T.copy()
    fake.tcp[2, 3] += 0.020  # stopped 20 mm over the grasp
    with pytest.raises(StepFailed, match="approach blocked 20 mm from the grasp"):
        cell.execute(plan)
    assert cell.approach_error_mm == pytest.approx(20.0, abs=0.01)
    fake.tcp[2, 3] = T[2, 3] + 0.010
    cell.grasp_world = T
    cell.execute(plan)
    assert cell.approach_error_mm == pytest.approx(10.0, abs=0.01)
    assert cell.grasp_world[2, 3] == pytest.approx(T[2, 3] + 0.010)  # the dispose lifts from where it closed


def test_guarded_goals_are_the_grasp_and_the_dispose_from_their_descent_knot_and_a_contact_is_counted():
    cell, fake = make_cell(stop_force=10.0, contact_back_off=0.0)
    T = grasp_at()
    fake.tcp = T
    # a guarded motion stops on the contact, an unguarded one runs through
    fake.motion = lambda plan, k: (
        io.Motion(False, "contact", 0.01, contact=True, contact_force=10.4, stopped_knot=15)
        if fake.runs[k][2] > 0
        else io.Motion(True)
    )
    cell.execute(planned_grasp(cell, T))
    cell.go_to_view("crate_far")
    assert [(r[2], r[3]) for r in fake.runs] == [(10.0, 12), (0.0, 0)]
    assert cell.take_contact_stops() == ["grasp"] and cell.take_contact_stops() == []


def test_an_approach_stopped_on_contact_backs_off_along_its_path_by_the_set_distance():
    cell, fake = make_cell(stop_force=10.0, contact_back_off=0.003)
    T = grasp_at()
    fake.tcp = T
    fake.motion = lambda plan, k: io.Motion(False, "contact", 0.0, contact=True, contact_force=10.2, stopped_knot=15.5)
    cell.execute(planned_grasp(cell, T))
    ((back, dt),) = fake.state_runs
    start, end = KIN.forward(back[0])[:3, 3], KIN.forward(back[-1])[:3, 3]
    assert dt == 0.05
    assert 1000 * np.linalg.norm(end - start) == pytest.approx(3.0, abs=0.05)
    assert end[2] > start[2]  # back up the way it came down


def test_a_reflex_during_a_motion_recovers_the_robot_and_fails_the_step_as_a_reflex():
    cell, fake = make_cell()
    T = grasp_at()
    plan = planned_grasp(cell, T)

    def reflex_on_the_way(plan, k):
        fake.reflex.update(REFLEX_MODE, cartesian_reflex=True)
        return io.Motion(False, "stopped by the reflex")

    fake.motion = reflex_on_the_way
    with pytest.raises(
        ReflexStop, match=r"collision reflex \(cartesian_reflex\) during the grasp trajectory; recovered"
    ):
        cell.execute(plan)
    assert fake.recoveries == 1 and not fake.reflex.in_reflex


def test_an_e_stop_refusal_waits_as_a_dependency_down_and_a_failed_dispose_with_the_fruit_held_is_planned_again():
    cell, fake = make_cell()
    cell.grasp_world = grasp_at()
    cell.all_cells = {c: np.eye(4) for c in range(3)}
    cell.all_cells[1][:3, 3] = [0.3, 0.4, 0.02]
    dispose = cell.plan_dispose(1)
    fake.motion = lambda plan, k: io.Motion(False, "e-stop is set")
    with pytest.raises(DependencyDown, match="e-stop is set"):
        cell.execute(dispose)
    release = cell.release_world.copy()
    fake.tcp = grasp_at(0.25)  # where the arm stopped
    fake.motion = lambda plan, k: io.Motion(k > 1, "stale joint states")  # the second run goes through
    cell.execute(dispose)
    kind, targets, _ = fake.requests[-1]
    assert kind == io.DISPOSE
    assert np.allclose(targets[0], fake.tcp) and np.allclose(targets[1], release)


def test_a_release_the_wrist_cannot_reach_at_the_grasps_yaw_is_planned_with_the_hand_turned():
    cell, fake = make_cell()
    cell.grasp_world = grasp_at()
    cell.all_cells = {4: np.eye(4)}
    fake.feasible = lambda kind, targets, k: k > 0  # the first yaw fails
    cell.plan_dispose(4)
    (_, first, _), (_, second, _) = fake.requests
    turn = np.degrees(np.arctan2(second[1][1, 0], second[1][0, 0]) - np.arctan2(first[1][1, 0], first[1][0, 0]))
    assert abs((turn + 180.0) % 360.0 - 180.0) == pytest.approx(180.0, abs=1e-6)
    fake.feasible = lambda kind, targets, k: False
    with pytest.raises(
        StepFailed,
        match=r"dispose into cell 4 infeasible: in collision with the crate \(and with the"
        r" hand turned \+180, \+90, -90 deg\)",
    ):
        cell.plan_dispose(4)


def test_a_dispose_carries_the_held_fruits_acceleration_bound_and_nothing_else_does():
    """The bound from the fruit's nominal pad friction, grip force and heaviest mass (an apple at
    10 N: 2 * 0.43 * 10 / 0.23 - 9.81 = 27.6 m/s^2) goes with every dispose request only."""
    cell, fake = make_cell()
    T = grasp_at()
    planned_grasp(cell, T)
    cell.grasp_world = T
    cell.all_cells = {4: np.eye(4)}
    cell.plan_dispose(4)
    kinds = [r[0] for r in fake.requests]
    assert kinds == [io.GRASP, io.DISPOSE]
    assert fake.carried[0] == 0.0
    assert fake.carried[1] == pytest.approx(2 * 0.43 * 10.0 / 0.23 - 9.81, abs=0.01)


def test_the_grid_maps_to_cells_in_world_and_the_occupied_ones_are_filled():
    cell, fake = make_cell()
    t = tray()
    cells = t.fruit_cells()
    free = np.ones((t.rows, t.cols), bool)
    r0, c0 = cells[0]
    free[r0, c0] = False
    T_cam = np.eye(4)
    T_cam[:3, 3] = [0.1, 0.2, 0.9]
    poses = []
    for r, c in cells:
        P = np.eye(4)
        P[:3, 3] = [0.085 * c, 0.085 * r, 0.5]
        poses.append(P)
    fake.grid = io.GridView(free, poses, T_cam)
    fake.tcp = view_pose(cell.s.grid_view)  # at the grid view already: no motion
    free_cells = cell.detect_grid(None)
    assert r0 * t.cols + c0 not in free_cells and len(free_cells) == len(cells) - 1
    assert cell.filled == {r0 * t.cols + c0}
    r, c = cells[1]
    assert np.allclose(cell.all_cells[r * t.cols + c][:3, 3], [0.1 + 0.085 * c, 0.2 + 0.085 * r, 1.4])
    assert fake.runs == []
    assert cell.detect_grid(None) == free_cells and len(fake.requests) == 0  # seen once a run


class FusingIO(FakeIO):
    """Answers fuse_views like cloud_fusion (views count up, reset on a look's first view; the
    target is seen from the second view on) and records which cloud each grasp request used."""

    def __init__(self, fused_grasps=True):
        super().__init__()
        self.fuse_calls, self.detect_calls, self.views, self.fused_grasps = [], [], 0, fused_grasps

    def fuse_views(self, obs, seg, target, reset):
        self.fuse_calls.append((target, reset))
        self.views = 1 if reset else self.views + 1
        return io.FusedView("fused cloud", 2 if self.views >= 2 else target, self.views, 300)

    def detect_grasps(self, obs, seg, fused=None):
        self.detect_calls.append(None if fused is None else (fused.cloud, fused.target))
        if fused is not None and not self.fused_grasps:
            return io.GraspAnswer(False, "no grasp on target 2")
        return io.GraspAnswer(True, "", 2, [np.eye(4)], [0.9], [0.06])


def test_grasps_come_from_the_fused_cloud_from_a_looks_second_view_on():
    cell, _ = make_cell(fuse_views=True)
    fake = FusingIO()
    cell.io = fake
    obs = io.Observation(0.0, np.zeros((0, 3)), np.eye(3), np.eye(4))
    seg = io.Segmentation(np.array([[0, 1, 1], [2, 2, 2]], np.uint8), [0.9, 0.8])
    cell.begin_look()
    cell.grasps(obs, seg)  # the first view: its own cloud; fusion starts with its most exposed fruit
    cell.grasps(obs, seg)  # the second: the fused cloud, on the target fusion found in it
    assert fake.fuse_calls == [(2, True), (0, False)]
    assert fake.detect_calls == [None, ("fused cloud", 2)]
    cell.begin_look()  # a new look (after a pick or a nudge) starts the fused cloud anew
    cell.grasps(obs, seg)
    assert fake.fuse_calls[-1] == (2, True) and fake.detect_calls[-1] is None
    # No grasp on the fused target: this view's own cloud is asked, for any fruit.
    fake.fused_grasps = False
    assert len(cell.grasps(obs, seg)) == 1 and fake.detect_calls[-2:] == [("fused cloud", 2), None]
    # Without fuse_views the fusion is never asked.
    plain, _ = make_cell(fuse_views=False)
    plain.io = FusingIO()
    plain.begin_look()
    plain.grasps(obs, seg)
    plain.grasps(obs, seg)
    assert plain.io.fuse_calls == [] and plain.io.detect_calls == [None, None]


def test_a_new_tray_is_one_seen_with_every_cell_free_after_the_poll_and_its_grid_is_measured_again():
    cell, fake = make_cell(wait_poll_s=1.5)
    t = tray()
    cells = t.fruit_cells()
    T_cam = np.eye(4)

    def grid(shift, free):
        poses = []
        for r, c in cells:
            P = np.eye(4)
            P[:3, 3] = [0.085 * c + shift, 0.085 * r, 0.5]
            poses.append(P)
        return io.GridView(free, poses, T_cam)

    full = np.zeros((t.rows, t.cols), bool)
    fake.grid = grid(0.0, full)
    fake.tcp = view_pose(cell.s.grid_view)
    assert cell.detect_grid(None) == [] and len(cell.filled) == len(cells)
    t0 = fake.t
    assert not cell.new_tray_seen()  # the full tray is still there
    assert fake.t - t0 == pytest.approx(1.5, abs=0.05)  # the poll; hand_pose reads add 10 ms each
    half = np.ones((t.rows, t.cols), bool)
    half[cells[0]] = False
    fake.grid = grid(0.0, half)  # a tray with one fruit left on it is not a new one
    assert not cell.new_tray_seen()
    fake.grid = grid(0.004, np.ones((t.rows, t.cols), bool))  # the new tray, 4 mm along x
    assert cell.new_tray_seen() and cell.filled == set()
    free = cell.detect_grid(None)
    assert len(free) == len(cells)
    r, c = cells[1]
    assert cell.all_cells[r * t.cols + c][0, 3] == pytest.approx(0.085 * c + 0.004)


def carry_samples(slip_at=None, width=0.072, fall=False, seconds=1.5, dt=0.005):
    """A dispose's carry from z 0.10 m up to 0.30 m and over, a 0.2 kg apple's weight on the hand
    once it is off the crate (after 0.1 s); from slip_at the load goes (fall: the fingers close
    on nothing as well)."""
    out = []
    for k in range(int(seconds / dt)):
        t = k * dt
        z = 0.10 + min(0.2, 0.4 * t)
        load = 1.96 if t > 0.1 else 0.5
        w = width
        if slip_at is not None and t >= slip_at:
            load = 0.1
            w = 0.0 if fall else width
        out.append((t, w, [0.0, 0.0, -load], z))
    return out


def test_a_watched_carry_without_a_slip_runs_to_its_end():
    cell, fake = make_cell(slip_watch=True)
    cell.grasp_world = grasp_at()
    cell.all_cells = {0: np.eye(4)}
    cell.all_cells[0][:3, 3] = [0.45, 0.27, 0.01]
    fake.carry = carry_samples()
    cell.execute(cell.plan_dispose(0))
    assert fake.watched == [True] and len(fake.runs) == 1


def test_a_fruit_slipping_in_the_carry_and_still_held_is_carried_back_over_the_crate():
    from fruitpack.loop.errors import SlipInCarry

    cell, fake = make_cell(slip_watch=True)
    cell.grasp_world = grasp_at()
    cell.all_cells = {0: np.eye(4)}
    cell.all_cells[0][:3, 3] = [0.45, 0.27, 0.01]
    fake.carry = carry_samples(slip_at=0.8)
    with pytest.raises(
        SlipInCarry, match=r"slipped in the carry \(the hand carries .* N of the 2.0 N it lifted\): put back"
    ) as e:
        cell.execute(cell.plan_dispose(0))
    assert e.value.held
    caught_at = fake.watch_stopped_at
    assert 0.8 + 0.05 <= caught_at < 0.8 + 0.1  # the hold time, a few polls
    kind, targets, _ = fake.requests[-1]
    lo, hi = crate().inner_bounds()
    over = targets[-1]
    assert kind == io.DISPOSE and np.allclose(over[:2, 3], (lo[:2] + hi[:2]) / 2)
    assert over[2, 3] == pytest.approx(hi[2] + 0.10) and over[2, 2] == pytest.approx(-1.0)
    assert len(fake.runs) == 2 and fake.watched == [True, False]  # the way back is not watched again
    assert np.allclose(cell.release_world, over)  # the return starts there


def test_a_fruit_that_fell_in_the_carry_is_reported_where_the_arm_stopped():
    from fruitpack.loop.errors import SlipInCarry

    cell, fake = make_cell(slip_watch=True)
    cell.grasp_world = grasp_at()
    cell.all_cells = {0: np.eye(4)}
    cell.all_cells[0][:3, 3] = [0.45, 0.27, 0.01]
    fake.carry = carry_samples(slip_at=0.5, fall=True)
    with pytest.raises(SlipInCarry, match="the fruit fell") as e:
        cell.execute(cell.plan_dispose(0))
    assert not e.value.held and len(fake.runs) == 1
    # unwatched: the same carry runs to its end and the fruit's loss shows only after it
    cell, fake = make_cell(slip_watch=False)
    cell.grasp_world = grasp_at()
    cell.all_cells = {0: np.eye(4)}
    cell.all_cells[0][:3, 3] = [0.45, 0.27, 0.01]
    fake.carry = carry_samples(slip_at=0.5, fall=True)
    cell.execute(cell.plan_dispose(0))
    assert fake.watched == [False]


def test_a_tray_check_finds_a_placed_fruit_gone_and_one_rolled_into_a_free_cell():
    cell, fake = make_cell()
    t = tray()
    cells = t.fruit_cells()
    ids = [r * t.cols + c for r, c in cells]
    free = np.ones((t.rows, t.cols), bool)
    free[cells[0]] = False  # full before the loop began
    poses = [np.eye(4) for _ in cells]
    fake.grid = io.GridView(free.copy(), poses, np.eye(4))
    fake.tcp = view_pose(cell.s.grid_view)
    cell.detect_grid(None)
    # The loop placed into cells 1, 2 and 3; cell 2's fruit rolled out into cell 5.
    now = free.copy()
    for k in (1, 3, 5):
        now[cells[k]] = False
    fake.grid = io.GridView(now, poses, np.eye(4))
    emptied, taken = cell.check_tray({ids[1], ids[2], ids[3]})
    assert (emptied, taken) == ({ids[2]}, {ids[5]})
    assert cell.filled == {ids[0], ids[1], ids[3], ids[5]}
    assert ids[2] in cell.detect_grid(None) and ids[5] not in cell.detect_grid(None)
    # a wrong grid is no check
    fake.grid = io.GridView(now, poses[:-1], np.eye(4))
    with pytest.raises(StepFailed, match="cell poses"):
        cell.check_tray(set())


def crate_cloud(dx, dy, yaw_deg, seed=0):
    """World points a camera above sees of the crate turned by yaw_deg about its centre and
    moved (dx, dy): its walls' tops, a floor with fruit up to the rim inside, the table from 4 cm
    beyond the walls (the walls hide the nearer table)."""
    c = crate()
    rng = np.random.default_rng(seed)
    half = c.inner_size[:2] / 2
    top = c.floor_z + c.inner_size[2]
    xs, ys = np.meshgrid(np.arange(-0.26, 0.26, 0.002), np.arange(-0.21, 0.21, 0.002))
    p = np.column_stack([xs.ravel(), ys.ravel()])
    a = np.abs(p)
    inside = np.all(a < half, axis=1)
    wall = ~inside & np.all(a < half + c.wall, axis=1)
    table = np.any(a > half + c.wall + 0.04, axis=1)
    z = np.full(len(p), np.nan)
    z[inside] = c.floor_z + rng.uniform(0.0, c.inner_size[2], inside.sum())  # fruit to the rim
    z[wall], z[table] = top, 0.0
    keep = np.isfinite(z)
    t = np.radians(yaw_deg)
    R = np.array([[np.cos(t), -np.sin(t)], [np.sin(t), np.cos(t)]])
    xy = p[keep] @ R.T + c.center_xy + [dx, dy]
    return np.column_stack([xy, z[keep]])


def test_a_refilled_crate_is_measured_and_a_moved_one_taken_and_passed_on():
    class CrateIO(FakeIO):
        def __init__(self, cloud):
            super().__init__()
            self.cloud, self.moved = cloud, []

        def frames_after(self, t):
            return io.Observation(t, self.cloud, np.eye(3), np.eye(4))

        def crate_moved(self, center_xy, yaw_deg):
            self.moved.append((np.array(center_xy), yaw_deg))

    cell, _ = make_cell()
    fake = CrateIO(crate_cloud(0.018, -0.012, 2.5))
    cell.io = fake
    fake.tcp = view_pose(cell.views[0])  # at the first view already: no motion
    nominal = crate().center_xy
    note = cell.crate_refilled()
    assert note.startswith("the crate measured +1") and note.endswith(": taken"), note
    ((centre, yaw),) = fake.moved
    assert np.allclose(centre, nominal + [0.018, -0.012], atol=0.0015) and abs(yaw - 2.5) < 0.3
    assert np.allclose(cell.g.crate.center_xy, centre) and cell.crate_yaw_deg == yaw
    # measured again where it now stands: kept, nothing passed on
    fake.cloud = crate_cloud(0.018, -0.012, 2.5, seed=1)
    assert cell.crate_refilled().endswith(": kept") and len(fake.moved) == 1
    # nothing like a crate in view: the step fails, the pose in force stays
    fake.cloud = np.column_stack([np.random.default_rng(2).uniform(-1, 1, (5000, 2)), np.zeros(5000)])
    with pytest.raises(StepFailed, match="the crate was not measured"):
        cell.crate_refilled()
