"""The robot cell's part in grading (fruitpack.loop.cell_grading, unit tier, on a fake CellIO):
the held fruit carried to the station at the turn nearer the grasp's, graded from the crate view
its grasp came from and one trigger; an outage's re-run does not carry it again; the reject bin
and the way back over the crate planned from where the arm is."""

import numpy as np
import pytest
from test_robot_cell import KIN, FakeIO, grasp_at

from fruitpack.loop import io
from fruitpack.loop.cell import Inspection
from fruitpack.loop.robot_cell import CellGeometry, RobotCell
from fruitpack.loop.settings import LoopSettings
from fruitpack.robot.params import load_gripper_params
from fruitpack.robot.transforms import rotation_angle_between
from fruitpack.workcell import R_STATION, crate, load_workcell, reject_bin_bounds, tray, view_pose

HOLD = np.asarray(load_workcell()["inspection"]["hold_point"], float)


class StationIO(FakeIO):
    def __init__(self):
        super().__init__()
        self.triggers, self.graded = 0, []

    def trigger_station(self):
        self.triggers += 1
        return ["near frame", "far frame"]

    def grade_fruit(self, crate_obs, centre, T_grasp, station, T_hold, radius):
        self.graded.append((crate_obs, centre, T_grasp, station, T_hold, radius))
        return Inspection("fancy", False, (0.0, 0.0, -1.0), 0.86)


def make_grading_cell():
    s = LoopSettings.from_config({})
    g = load_gripper_params()
    views = {v: view_pose(v) for v in set(s.views) | {s.grid_view, s.recovery_view or s.grid_view}}
    geometry = CellGeometry(
        views, tray(), crate(), g.max_opening, g.fingertip_below_tcp, "camera", HOLD, reject_bin_bounds()
    )
    fake = StationIO()
    return RobotCell(fake, s, geometry, KIN), fake


def crate_view(centre_world, T_world_cam, r=0.036):
    """A sphere's visible cap as a depth camera samples it (one point per pixel the sphere
    covers), in the camera frame; its instance mask (id 1) and K."""
    K = np.array([[600.0, 0.0, 320.0], [0.0, 600.0, 240.0], [0.0, 0.0, 1.0]])
    c = (np.linalg.inv(T_world_cam) @ np.append(centre_world, 1.0))[:3]
    v, u = np.mgrid[0:480, 0:640]
    rays = np.stack([(u - 320.0) / 600.0, (v - 240.0) / 600.0, np.ones_like(u, float)], axis=-1)
    rays /= np.linalg.norm(rays, axis=-1, keepdims=True)
    b = rays @ c
    disc = b**2 - (c @ c - r**2)
    hit = disc > 0
    t = b[hit] - np.sqrt(disc[hit])  # the nearer crossing
    pts = rays[hit] * t[:, None]
    inst = np.zeros((480, 640), np.uint8)
    inst[hit] = 1
    return io.Observation(1.0, pts, K, T_world_cam), io.Segmentation(inst, [0.9])


def test_the_held_fruit_is_carried_to_the_station_and_graded_from_the_crate_view_and_a_trigger():
    cell, fake = make_grading_cell()
    c, s_ = np.cos(2.6), np.sin(2.6)  # a grasp turned 149 deg from the station's closing axis
    T = grasp_at(0.05)
    T[:3, :3] = np.array([[c, -s_, 0.0], [s_, c, 0.0], [0.0, 0.0, 1.0]]) @ T[:3, :3]
    cell.grasp_world = T
    T_cam = view_pose("top")
    obs, seg = crate_view(T[:3, 3], T_cam)
    cell.grasp_view = (obs, seg, 1)
    fake.tcp = np.eye(4)
    fake.tcp[:3, :3], fake.tcp[:3, 3] = np.diag([-1.0, -1.0, 1.0]) @ R_STATION, HOLD + [0.0, 0.0, 0.002]
    result = cell.inspect(None)
    assert result.grade == "fancy" and fake.triggers == 1
    kind, targets, _ = fake.requests[0]
    assert kind == io.DISPOSE and np.allclose(targets[0], T)
    # the station's turn nearer the grasp's: the flipped one here (31 deg away, not 149)
    assert np.degrees(rotation_angle_between(T[:3, :3], targets[1][:3, :3])) == pytest.approx(180 - 149, abs=0.5)
    assert np.allclose(targets[1][:3, 3], HOLD)
    crate_obs, centre, T_grasp, station, T_hold, radius = fake.graded[0]
    assert crate_obs is obs and station == ["near frame", "far frame"] and np.allclose(T_grasp, T)
    assert np.allclose(T_hold, fake.tcp)  # the TCP as it stands, not the plan's target
    assert radius == pytest.approx(0.035)  # half the fingers' 70 mm
    # the centre from the cap's points: the fruit's own centre within 3 mm
    assert 1e3 * np.linalg.norm(centre - T[:3, 3]) < 3.0
    # run again (an outage during the trigger): no second carry
    cell.inspect(None)
    assert len(fake.requests) == 1 and fake.triggers == 2


def test_the_reject_bin_and_the_way_back_are_planned_from_where_the_arm_is():
    cell, fake = make_grading_cell()
    cell.grasp_world = grasp_at(0.05)
    cell.carry_start = np.eye(4)
    cell.carry_start[:3, :3], cell.carry_start[:3, 3] = R_STATION, HOLD
    cell.plan_reject()
    _, targets, _ = fake.requests[-1]
    lo, hi = reject_bin_bounds()
    assert np.allclose(targets[0], cell.carry_start)
    assert np.allclose(targets[1][:2, 3], (lo[:2] + hi[:2]) / 2) and targets[1][2, 3] > hi[2]
    assert np.allclose(targets[1][:3, 2], [0.0, 0.0, -1.0])  # let go straight down
    fake.tcp = cell.carry_start.copy()
    cell.put_back()
    _, targets, _ = fake.requests[-1]
    clo, chi = crate().inner_bounds()
    assert np.allclose(targets[0], fake.tcp) and np.allclose(targets[1][:2, 3], (clo[:2] + chi[:2]) / 2)
    fake.feasible = lambda kind, targets, k: False
    with pytest.raises(Exception, match="reject bin is not reachable"):
        cell.plan_reject()
