"""The sim's robot-side models without ROS: the velocity command interface, the gripper,
and the MuJoCo arm generated from the URDF."""

import math

import mujoco
import numpy as np
import pytest
from arm_helpers import wall_approach

from fruitpack import _core, paths
from fruitpack.robot.ik import pose_error, resolved_rate, solve_ik, top_down_grasp_pose
from fruitpack.sim.driver import ArmDriver
from fruitpack.sim.runner import SimRunner
from fruitpack.sim.world import SimWorld
from fruitpack.workcell import tray


@pytest.fixture(scope="module")
def kin():
    return _core.RobotKinematics.from_file(str(paths.URDF_PATH))


def test_driver_validates_commands_and_times_them_out(robot):
    d = ArmDriver(robot.velocity_max, command_timeout=0.02)
    assert d.command([0.1] * 7, now=1.0) is None
    assert np.allclose(d.velocity(1.015), 0.1)
    assert np.allclose(d.velocity(1.021), 0.0)  # older than the timeout
    assert "non-finite" in d.command([math.nan] + [0.0] * 6, now=1.0)
    assert "expected 7" in d.command([0.0] * 6, now=1.0)
    assert "exceeds its limit" in d.command([0, 0, 0, 0, 0, 0, 3.0], now=1.0)
    assert d.rejected == 3
    keep = ArmDriver(robot.velocity_max, command_timeout=0.0)
    keep.command([0.2] * 7, now=0.0)
    assert np.allclose(keep.velocity(100.0), 0.2)  # a plain JointGroupVelocityController


def test_mujoco_arm_matches_the_urdf_kinematics(kin, robot, rng):
    world = SimWorld.build("apple", 0, 0)
    site = mujoco.mj_name2id(world.model, mujoco.mjtObj.mjOBJ_SITE, "tcp")
    for q in rng.uniform(robot.position_min, robot.position_max, size=(20, 7)):
        world.reset_robot(q)
        T = kin.forward(q)
        assert np.linalg.norm(world.data.site_xpos[site] - T[:3, 3]) < 1e-9
        assert np.allclose(world.data.site_xmat[site].reshape(3, 3), T[:3, :3], atol=1e-9)


def test_joint_velocity_is_tracked_and_stops_within_the_timeout(robot):
    runner = SimRunner("apple", 0, 0)
    q0 = runner.joint_state().position[:7].copy()
    for k in range(1000):
        if k % 10 == 0:
            runner.command([0.2, 0, 0, 0, 0, 0, -0.3])
        runner.step()
    moved = runner.joint_state().position[:7] - q0
    assert moved[0] == pytest.approx(0.2, abs=0.005) and moved[6] == pytest.approx(-0.3, abs=0.005)
    for _ in range(40):
        runner.step()
    assert np.max(np.abs(runner.joint_state().velocity[:7])) < 1e-3


def test_the_runner_says_whether_the_arm_or_the_fingers_move():
    # the sim node paces itself by it (max_real_time_factor while moving, idle_real_time_factor still)
    runner = SimRunner("apple", 0, 0)
    runner.step()
    assert not runner.moving
    runner.command([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.05])
    runner.step()
    assert runner.moving
    for _ in range(30):  # the command times out after 20 ms: the arm stands still
        runner.step()
    assert not runner.moving
    assert runner.gripper.move(0.02, 0.05) is None
    runner.step()
    assert runner.moving
    for _ in range(3000):
        runner.step()
        if runner.gripper.done is not None:
            break
    assert runner.gripper.done is not None and not runner.moving


def test_settled_fruit_sleeps_while_the_arm_moves_and_wakes_when_the_hand_reaches_it(kin):
    runner = SimRunner("apple", 15, 0)
    w = runner.world
    settled = w.fruit_positions().copy()
    for k in range(600):
        if k % 10 == 0:
            runner.command([0.3, 0, 0, 0, 0, 0, 0])
        runner.step()
    assert w.data.ntree_awake == 1, "only the arm is awake"  # its tree never sleeps
    assert np.abs(w.fruit_positions() - settled).max() < 1e-5  # 10 um: it moves a little before it sleeps
    # The same scene without sleep: the settled pile stays within 1 mm too, so sleep froze nothing.
    awake = SimWorld.build("apple", 15, 0)
    awake.settle()
    for _ in range(600):
        mujoco.mj_step(awake.model, awake.data)
    assert np.abs(awake.fruit_positions() - settled).max() < 0.001
    top = int(np.argmax(settled[:, 2]))
    q, ok = solve_ik(kin, top_down_grasp_pose(settled[top] + [0, 0, 0.12]), runner.robot.ready_pose)
    assert ok and runner.set_joint_positions(q) is None
    servo(runner, kin, top_down_grasp_pose(settled[top] + [0, 0, -0.03]), 1500)  # the hand pushes into it
    assert w.data.ntree_awake > 1
    assert np.linalg.norm(w.fruit_positions()[top] - settled[top]) > 0.001  # pushed: awake and simulated


def pad_forces(runner):
    """Normal force each finger presses the fruit with (N)."""
    w = runner.world
    out = {"panda_leftfinger": 0.0, "panda_rightfinger": 0.0}
    f = np.zeros(6)
    for k in range(w.data.ncon):
        c = w.data.contact[k]
        for a, b in ((c.geom1, c.geom2), (c.geom2, c.geom1)):
            body = mujoco.mj_id2name(w.model, mujoco.mjtObj.mjOBJ_BODY, w.model.geom_bodyid[b])
            if w._geom_to_fruit[a] >= 0 and body in out:
                mujoco.mj_contactForce(w.model, w.data, k, f)
                out[body] += abs(f[0])
    return out


def servo(runner, kin, T_goal, steps):
    for k in range(steps):
        if k % 5 == 0:
            q = runner.joint_state().position[:7]
            twist = 2.0 * pose_error(kin.forward(q), T_goal)
            n = np.linalg.norm(twist[:3])
            if n > 0.1:
                twist[:3] *= 0.1 / n
            runner.command(resolved_rate(kin, q, twist, limits=runner.robot.velocity_max * 0.5))
        runner.step()


def test_grasp_holds_an_apple_through_a_lift_and_slip_fault_drops_it(kin):
    runner = SimRunner("apple", 1, 5)
    apple = runner.ground_truth()[0].position
    q, ok = solve_ik(kin, top_down_grasp_pose(apple + [0, 0, 0.12]), runner.robot.ready_pose)
    assert ok and runner.set_joint_positions(q) is None
    servo(runner, kin, top_down_grasp_pose(apple), 3000)
    assert runner.gripper.grasp(0.073, 0.01, 0.01, 0.05, 20.0) is None
    while runner.gripper.done is None:
        runner.step()
    assert runner.gripper.done.success, runner.gripper.done.error
    assert 0.06 < runner.gripper.width() < 0.08
    for _ in range(300):
        runner.step()
    force = pad_forces(runner)
    assert force["panda_leftfinger"] == pytest.approx(20.0, rel=0.15), force
    assert force["panda_rightfinger"] == pytest.approx(20.0, rel=0.15), force
    # The damage truth's grip force is the commanded force, closing transient included (the
    # lift below starts with a step in velocity that pushes the fruit sideways into one pad).
    assert runner.ground_truth()[0].damage.max_grip_force == pytest.approx(20.0, rel=0.1)
    servo(runner, kin, top_down_grasp_pose(apple + [0, 0, 0.10]), 3000)
    held = runner.ground_truth()[0]
    assert held.location == "gripper" and held.position[2] - apple[2] > 0.09
    runner.set_fault("slip_held_fruit", True)
    for _ in range(1500):
        runner.step()
    dropped = runner.ground_truth()[0]
    assert dropped.location != "gripper" and dropped.position[2] < held.position[2] - 0.05
    assert runner.stats.arm_contact_steps == 0, runner.stats.last_arm_contact  # only the fingers touched


def test_the_hand_landing_on_a_crate_wall_is_counted_as_an_arm_contact(kin):
    runner = SimRunner("apple", 0, 0)
    above, into_wall = wall_approach(runner, kin, height_above_rim=0.15)
    assert runner.gripper.move(0.08, 0.1) is None
    servo(runner, kin, above, 300)
    assert runner.stats.arm_contact_steps == 0
    # The open fingers straddle the wall; the hand comes down on it.
    servo(runner, kin, into_wall, 3000)
    assert runner.stats.arm_contact_steps > 0
    assert runner.stats.last_arm_contact.endswith("crate/wall_xmin"), runner.stats.last_arm_contact


def test_grasp_on_nothing_fails_and_bad_goals_are_refused():
    runner = SimRunner("apple", 0, 0)
    g = runner.gripper
    assert g.grasp(0.05, 0.005, 0.005, 0.1, 20.0) is None
    while g.done is None:
        runner.step()
    assert not g.done.success and "outside" in g.done.error
    assert g.move(0.2, 0.1) is not None
    assert g.grasp(0.05, 0.005, 0.005, 0.1, 500.0) is not None
    assert g.move(math.nan, 0.1) is not None
    assert g.move(0.08, 0.1) is None
    while g.done is None:
        runner.step()
    assert g.done.success and abs(g.width() - 0.08) < 0.001


def test_camera_faults(kin):
    runner = SimRunner("apple", 3, 0)
    runner.set_fault("nan_depth", True)
    assert np.all(np.isnan(runner.render().depth))
    runner.set_fault("nan_depth", False)
    runner.set_fault("zero_depth", True)
    assert np.all(runner.render().depth == 0)
    runner.set_fault("zero_depth", False)
    runner.set_fault("freeze_camera", True)
    first = runner.render()
    runner.command([0.3] * 7)
    for _ in range(200):
        runner.step()
    assert runner.render() is first
    assert runner.set_fault("no_such_fault", True) is not None
    runner.close()


def test_wrist_camera_sits_where_tf_puts_it(robot, rng):
    """MuJoCo's wrist camera = FK(panda_link8) * hand-eye mount * camera_link->optical, the
    chain TF publishes (robot_state_publisher, the calibration, the camera driver)."""
    from fruitpack.robot.params import R_LINK_TO_OPTICAL, camera_mount_matrix

    kin8 = _core.RobotKinematics.from_file(str(paths.URDF_PATH), "panda_link0", "panda_link8")
    world = SimWorld.build("apple", 0, 0)
    T_link8_optical = camera_mount_matrix()
    T_link8_optical[:3, :3] = T_link8_optical[:3, :3] @ R_LINK_TO_OPTICAL
    for q in rng.uniform(robot.position_min, robot.position_max, size=(10, 7)):
        world.reset_robot(q)
        np.testing.assert_allclose(world.camera_pose("wrist"), kin8.forward(q) @ T_link8_optical, atol=1e-9)


def test_a_true_mount_offset_moves_the_simulated_camera_only(robot):
    offset = np.eye(4)
    offset[:3, 3] = [0.003, -0.002, 0.004]
    nominal = SimWorld.build("apple", 0, 0)
    shifted = SimWorld.build("apple", 0, 0, true_mount_offset=offset)
    d = shifted.camera_pose("wrist")[:3, 3] - nominal.camera_pose("wrist")[:3, 3]
    assert np.linalg.norm(d) == pytest.approx(np.linalg.norm(offset[:3, 3]), abs=1e-9)


def test_the_marker_fault_covers_the_first_tray_marker_and_restores_it():
    from fruitpack.vision.grid import GridDetector
    from fruitpack.workcell import tray

    runner = SimRunner("apple", 0, 0)
    world, detector = runner.world, GridDetector()
    first = min(m for _, _, m in tray().marker_cells)
    seen = detector.detect(world.render("tray_view").rgb, world.intrinsics.K)
    assert seen.found
    runner.set_fault("hide_tray_marker", True)
    covered = detector.detect(world.render("tray_view").rgb, world.intrinsics.K)
    assert not covered.found and str(first) in covered.status, covered.status
    runner.set_fault("hide_tray_marker", False)
    assert detector.detect(world.render("tray_view").rgb, world.intrinsics.K).found
    runner.close()


def test_a_placed_fruit_knocked_off_the_tray_lands_on_the_table_and_the_trays_own_stay():
    """The knock_placed_fruit_off fault (the tray check's scenario): a crate fruit in the one
    free cell of a tray_one_free scene goes to the table; the fruit the scene put in the other
    cells stay in them."""
    runner = SimRunner("apple", 2, 4, layout="tray_one_free")
    w = runner.world
    t = tray() if w.cell is None else w.cell.true_tray()
    r, c = t.fruit_cells()[-1]
    jnt = w.model.body_jntadr[w.fruit_body_ids[0]]
    adr = w.model.jnt_qposadr[jnt]
    p = t.cell_center_world(r, c)
    w.data.qpos[adr : adr + 7] = [p[0], p[1], p[2] + 0.04, 1, 0, 0, 0]
    mujoco.mj_forward(w.model, w.data)
    for _ in range(500):
        runner.step()
    before = {f.id: f for f in runner.ground_truth()}
    assert before[0].location == "tray" and before[0].cell == (r, c)
    assert runner.set_fault("knock_placed_fruit_off", True) is None
    for _ in range(500):
        runner.step()
    after = {f.id: f for f in runner.ground_truth()}
    assert after[0].location == "table" and after[1].location == "crate"
    on_tray = [f for f in after.values() if f.location == "tray"]
    assert len(on_tray) == len(t.fruit_cells()) - 1 and (r, c) not in {f.cell for f in on_tray}
    runner.close()
