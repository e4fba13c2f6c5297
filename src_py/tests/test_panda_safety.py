"""The simulated arm behaves as a Panda under franka_control: joint torques within the URDF's
effort limits, and a collision reflex at franka_control's thresholds that stops the arm and
refuses motion until error recovery."""

import numpy as np
import pytest
from arm_helpers import wall_approach

from fruitpack import _core, paths
from fruitpack.robot.ik import pose_error, resolved_rate
from fruitpack.sim.franka_safety import CollisionReflex, CollisionThresholds, RobotMode, torque_limited_command
from fruitpack.sim.runner import SimRunner


@pytest.fixture(scope="module")
def kin():
    return _core.RobotKinematics.from_file(str(paths.URDF_PATH))


def drive(runner, kin, T_goal, steps, speed=0.15, on_step=None):
    """Resolved-rate servo towards T_goal at up to `speed` m/s, a command every 5 ms."""
    for k in range(steps):
        if k % 5 == 0:
            q = runner.joint_state().position[:7]
            twist = 2.0 * pose_error(kin.forward(q), T_goal)
            n = np.linalg.norm(twist[:3])
            if n > speed:
                twist[:3] *= speed / n
            runner.command(resolved_rate(kin, q, twist, limits=runner.robot.velocity_max * 0.5))
        runner.step()
        if on_step is not None:
            on_step(k)


def test_thresholds_come_from_franka_controls_config():
    t = CollisionThresholds.from_config()
    assert list(t.joint_collision) == [20, 20, 18, 18, 16, 14, 12]
    assert list(t.cartesian_collision) == [20, 20, 20, 25, 25, 25]


def test_the_reflex_filters_spikes_and_trips_on_a_sustained_push():
    r = CollisionReflex(CollisionThresholds.from_config(), dt=0.001)
    spike = np.zeros(7)
    spike[1] = 100.0  # one 1 ms contact spike of 100 Nm: filtered to 17 Nm, under the 20 Nm threshold
    assert r.update(spike, np.zeros(6)) is None and not r.in_reflex
    push = np.zeros(7)
    push[1] = 30.0
    causes = [r.update(push, np.zeros(6)) for _ in range(20)]
    assert r.in_reflex and sum(c is not None for c in causes) == 1 and "joint 2" in r.cause
    assert r.state().robot_mode == RobotMode.REFLEX and r.state().joint_reflex and r.state().joint_collision[1] == 1
    r.recover()
    assert r.state().robot_mode == RobotMode.MOVE and not r.state().joint_reflex


def test_the_arm_driven_into_the_crate_wall_stops_in_reflex_until_recovery(kin):
    runner = SimRunner("apple", 0, 0, collision_reflex=True)
    above, into_wall = wall_approach(runner, kin)
    assert runner.gripper.move(0.08, 0.1) is None
    drive(runner, kin, above, 300)
    assert runner.safety_state().robot_mode == RobotMode.MOVE
    tripped = {}

    def watch(k):
        if runner.reflex.in_reflex and "step" not in tripped:
            tripped.update(step=k, v=runner.joint_state().velocity[:7].copy())

    drive(runner, kin, into_wall, 3000, on_step=watch)
    assert "step" in tripped, "the hand landed on the wall without a reflex"
    state = runner.safety_state()
    assert (
        state.robot_mode == RobotMode.REFLEX and state.reflexes == 1 and (state.joint_reflex or state.cartesian_reflex)
    )
    # It stopped within the Panda's stop bound (SPEC: |v|/a_max + a_max/j_max + 2 ms, per joint)
    # from the speed it had when the reflex tripped.
    r = runner.robot
    bound = float(np.max(np.abs(tripped["v"]) / r.acceleration_max + r.acceleration_max / r.jerk_max)) + 0.002
    # Replay: the same approach, timing the stop from the trip.
    runner2 = SimRunner("apple", 0, 0, collision_reflex=True)
    wall_approach(runner2, kin)
    runner2.gripper.move(0.08, 0.1)
    drive(runner2, kin, above, 300)
    stop = {}

    def time_stop(k):
        if runner2.reflex.in_reflex:
            stop.setdefault("t0", runner2.time)
            # stopped: every joint under 0.05 rad/s (the wall's contact then pushes the yielding
            # arm back off it at a few hundredths of a rad/s, which is not the drive's motion)
            if "t1" not in stop and np.max(np.abs(runner2.joint_state().velocity[:7])) < 0.05:
                stop["t1"] = runner2.time

    drive(runner2, kin, into_wall, tripped["step"] + 200, on_step=time_stop)
    assert stop["t1"] - stop["t0"] <= bound, (stop, bound)
    # Motion is refused while in REFLEX ...
    q = runner.joint_state().position[:7].copy()
    reason = runner.command([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.2])
    assert reason is not None and "REFLEX" in reason
    for _ in range(200):
        runner.command([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.2])
        runner.step()
    assert abs(runner.joint_state().position[6] - q[6]) < 1e-3
    # ... and works again after error recovery: the arm backs off the wall.
    assert runner.error_recovery() is None
    drive(runner, kin, above, 3000)
    assert runner.safety_state().robot_mode == RobotMode.MOVE
    T = kin.forward(runner.joint_state().position[:7])
    assert np.linalg.norm(T[:3, 3] - above[:3, 3]) < 0.005


def test_no_joint_ever_exceeds_its_effort_limit_in_a_blocked_approach(kin):
    # Reflex off: the arm pushes into the wall as hard as its motors allow.
    runner = SimRunner("apple", 0, 0, collision_reflex=False)
    above, into_wall = wall_approach(runner, kin)
    runner.gripper.move(0.08, 0.1)
    drive(runner, kin, above, 300)
    worst = np.zeros(7)

    def record(k):
        np.maximum(worst, np.abs(runner.joint_state().effort[:7]), out=worst)

    drive(runner, kin, into_wall, 3000, speed=0.3, on_step=record)
    limits = runner.robot.effort_max
    assert np.all(worst <= limits * (1 + 1e-9)), (worst, limits)
    assert np.any(worst > 0.95 * limits), worst  # the wall really blocked it: some joint at its limit
    assert not runner.reflex.in_reflex and np.max(np.abs(runner.safety_state().tau_ext)) > 20.0


def test_the_servo_setpoint_keeps_servo_plus_gravity_within_the_limit():
    kv, limit = np.array([2000.0, 600.0]), np.array([87.0, 12.0])
    gravity = np.array([40.0, -3.0])
    qd = np.zeros(2)
    # a small change passes unchanged: the torque it asks for is within the limit
    assert np.allclose(torque_limited_command(np.array([0.01, 0.001]), qd, gravity, kv, limit), [0.01, 0.001])
    # a step to 0.5 rad/s would ask 1000 Nm + 40 Nm of joint 1: the setpoint asks for 87 Nm in all
    v = torque_limited_command(np.array([0.5, -0.5]), qd, gravity, kv, limit)
    total = kv * (v - qd) + gravity
    assert np.allclose(total, [87.0, -12.0])
