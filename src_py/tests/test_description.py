"""The URDF is generated from the YAMLs, is up to date, and carries the figures of SPEC."""

import xml.etree.ElementTree as ET

import numpy as np
import pytest

from fruitpack import paths
from fruitpack.robot import params as params_module
from fruitpack.robot.transforms import quaternion_to_matrix, rot_z
from fruitpack.robot.urdf import build_urdf


@pytest.fixture(scope="module")
def urdf_root():
    return ET.parse(paths.URDF_PATH).getroot()


def test_committed_urdf_is_the_generator_output(robot, gripper):
    assert paths.URDF_PATH.read_text() == build_urdf(robot, gripper), "run `fruitpack gen-urdf`"


def test_frames_of_rep105_and_spec_exist(urdf_root):
    links = {link.get("name") for link in urdf_root.iter("link")}
    expected = {"world", "panda_hand", "panda_hand_tcp", "panda_leftfinger", "panda_rightfinger"}
    expected |= {f"panda_link{i}" for i in range(9)}
    assert expected <= links
    assert "camera_link" not in links  # the calibration YAML owns panda_link8 -> camera_link


def test_fingers_open_to_the_gripper_maximum(urdf_root, gripper):
    joints = {j.get("name"): j for j in urdf_root.iter("joint")}
    f1, f2 = joints["panda_finger_joint1"], joints["panda_finger_joint2"]
    assert f1.get("type") == "prismatic"
    assert 2 * float(f1.find("limit").get("upper")) == pytest.approx(gripper.max_opening) == pytest.approx(0.08)
    assert f2.find("mimic").get("joint") == "panda_finger_joint1"
    assert float(f1.find("origin").get("xyz").split()[2]) == pytest.approx(gripper.finger_mount_z)


def test_pad_inner_faces_meet_at_zero_opening(urdf_root, gripper):
    """At joint value w/2 the pads' inner faces are w apart: the opening is what the
    gripper reports."""
    left = next(link for link in urdf_root.iter("link") if link.get("name") == "panda_leftfinger")
    pad = next(c for c in left.iter("collision") if c.get("name") == "pad")
    y_centre = float(pad.find("origin").get("xyz").split()[1])
    thickness = float(pad.find("geometry/box").get("size").split()[1])
    assert y_centre - thickness / 2 == pytest.approx(0.0, abs=1e-12)


def test_tcp_is_the_centre_of_the_pads(urdf_root, gripper):
    joints = {j.get("name"): j for j in urdf_root.iter("joint")}
    tcp_z = float(joints["panda_hand_tcp_joint"].find("origin").get("xyz").split()[2])
    assert tcp_z == pytest.approx(gripper.finger_mount_z + gripper.finger_length - gripper.pad_length / 2)


def test_every_arm_link_has_a_collision_envelope(urdf_root, robot):
    for i in range(8):
        link = next(link for link in urdf_root.iter("link") if link.get("name") == f"panda_link{i}")
        assert link.findall("collision"), f"panda_link{i} has no collision geometry"


def test_nominal_hand_eye_puts_the_camera_on_its_housing_looking_along_the_approach(robot, gripper):
    cal = params_module.load_hand_eye()
    assert (cal["parent_frame"], cal["child_frame"]) == ("panda_link8", "camera_link")
    # camera_link in the panda_hand frame:
    R_hand_in_flange = rot_z(robot.hand_yaw_on_flange)
    p = R_hand_in_flange.T @ cal["translation"]
    R = R_hand_in_flange.T @ quaternion_to_matrix(cal["rotation"])
    box = gripper.camera_housing
    np.testing.assert_allclose(p[:2], box.center[:2], atol=1e-9)
    assert p[2] == pytest.approx(box.center[2] + box.size[2] / 2)  # front face
    np.testing.assert_allclose(R[:, 0], [0.0, 0.0, 1.0], atol=1e-9)  # camera x = approach


def test_inconsistent_parameters_are_rejected(tmp_path):
    text = (paths.DESCRIPTION_CONFIG / "panda_kinematics.yaml").read_text()
    bad = tmp_path / "bad.yaml"
    bad.write_text(text.replace("ready_pose: [0.0,", "ready_pose: [9.0,"))
    with pytest.raises(ValueError, match="ready_pose"):
        params_module.load_robot_params(bad)
    bad.write_text(text.replace("velocity_max: [2.1750, ", "velocity_max: ["))
    with pytest.raises(ValueError, match="expected 7 values"):
        params_module.load_robot_params(bad)
    with pytest.raises(FileNotFoundError, match="not found"):
        params_module.load_robot_params(tmp_path / "missing.yaml")
