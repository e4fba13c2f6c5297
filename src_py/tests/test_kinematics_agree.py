"""KDL (C++, through the pybind11 module) against an independent DH computation in Python."""

import numpy as np
import pytest

from fruitpack import _core, paths
from fruitpack.robot import dh
from fruitpack.robot.transforms import rotation_angle_between


@pytest.fixture(scope="module")
def kdl_tcp():
    return _core.RobotKinematics.from_file(str(paths.URDF_PATH))


def random_configurations(robot, rng, n):
    return rng.uniform(robot.position_min, robot.position_max, size=(n, robot.dof))


def test_tcp_pose_agrees_with_dh_at_100_configurations(kdl_tcp, robot, gripper, rng):
    pos_err, rot_err = [], []
    for q in random_configurations(robot, rng, 100):
        T_kdl = kdl_tcp.forward(q)
        T_dh = dh.tcp_pose(q, robot, gripper)
        pos_err.append(np.linalg.norm(T_kdl[:3, 3] - T_dh[:3, 3]))
        rot_err.append(rotation_angle_between(T_kdl[:3, :3], T_dh[:3, :3]))
    assert max(pos_err) < 1e-6, f"worst position error {max(pos_err):.3g} m"
    assert max(rot_err) < 1e-6, f"worst rotation error {max(rot_err):.3g} rad"


def test_flange_agrees_with_dh(robot, rng):
    kdl_flange = _core.RobotKinematics.from_file(str(paths.URDF_PATH), "panda_link0", "panda_link8")
    for q in random_configurations(robot, rng, 20):
        np.testing.assert_allclose(kdl_flange.forward(q), dh.flange_pose(q, robot), atol=1e-9)


def test_limits_come_from_the_yaml(kdl_tcp, robot):
    assert kdl_tcp.joint_names == robot.joint_names
    np.testing.assert_allclose(kdl_tcp.lower_limits, robot.position_min)
    np.testing.assert_allclose(kdl_tcp.upper_limits, robot.position_max)
    np.testing.assert_allclose(kdl_tcp.velocity_limits, robot.velocity_max)


def test_ready_pose_points_the_gripper_down(kdl_tcp, robot):
    T = kdl_tcp.forward(robot.ready_pose)
    assert T[2, 2] == pytest.approx(-1.0, abs=1e-9)  # approach axis along world -z
    assert 0.3 < T[0, 3] < 0.7 and 0.2 < T[2, 3] < 0.6


def test_jacobian_matches_finite_differences(kdl_tcp, robot, rng):
    q = random_configurations(robot, rng, 1)[0]
    J = kdl_tcp.jacobian(q)
    assert J.shape == (6, 7)
    h = 1e-7
    for j in range(7):
        dq = np.zeros(7)
        dq[j] = h
        dp = (kdl_tcp.forward(q + dq)[:3, 3] - kdl_tcp.forward(q - dq)[:3, 3]) / (2 * h)
        np.testing.assert_allclose(J[:3, j], dp, atol=1e-6)


def test_bad_input_raises_clear_errors(kdl_tcp):
    with pytest.raises(ValueError, match="expected 7 joint values"):
        kdl_tcp.forward(np.zeros(6))
    with pytest.raises(ValueError, match="no kinematic chain"):
        _core.RobotKinematics.from_file(str(paths.URDF_PATH), "panda_link0", "camera_link")
    with pytest.raises(ValueError, match="cannot read URDF"):
        _core.RobotKinematics.from_file("no/such/file.urdf")
    with pytest.raises(ValueError, match="not parse"):
        _core.RobotKinematics("<robot name='broken'><link name='a'/>", "a", "b")
