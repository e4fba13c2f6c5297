"""hw.launch without the real drivers: `fruitpack check-hw-launch` names every missing driver
package and where it comes from (roslaunch alone stops at the first with "Resource not
found"); with packages of the same names and launch arguments as franka_ros, ros_control and
realsense-ros on the package path, hw.launch passes roslaunch's check and puts the arm's
drivers on the rt machine and the camera on the gpu machine."""

import json
import os
import subprocess

import pytest

roslaunch_config = pytest.importorskip("roslaunch.config")

STUB_LAUNCHES = {
    # the arguments hw.launch passes, as the real launch files declare them (facts.md sections 2, 3)
    "franka_control": ("franka_control.launch", ["robot_ip", "load_gripper"], "franka_control_node"),
    "realsense2_camera": (
        "rs_camera.launch",
        ["align_depth", "serial_no", "color_width", "color_height", "color_fps", "depth_fps"],
        "realsense2_camera_manager",
    ),
}


def _stub_packages(root):
    for name in ("franka_control", "franka_gripper", "realsense2_camera", "controller_manager", "velocity_controllers"):
        pkg = root / name
        (pkg / "launch").mkdir(parents=True)
        (pkg / "package.xml").write_text(
            f'<?xml version="1.0"?><package format="2"><name>{name}</name>'
            "<version>0.0.0</version><description>test stand-in</description>"
            '<maintainer email="t@t">t</maintainer><license>BSD</license></package>'
        )
        if name in STUB_LAUNCHES:
            launch, args, node = STUB_LAUNCHES[name]
            decl = "".join(f'<arg name="{a}"/>' for a in args)
            (pkg / "launch" / launch).write_text(
                f'<launch>{decl}<node pkg="{name}" type="{node}" name="{node}"/></launch>'
            )


def test_missing_drivers_are_named_with_their_source():
    out = subprocess.run(["fruitpack", "check-hw-launch", "--json"], capture_output=True, text=True, timeout=120)
    assert out.returncode == 1, out.stderr
    missing = {m["package"]: m["from"] for m in json.loads(out.stdout.strip().splitlines()[-1])["missing"]}
    assert {"franka_control", "realsense2_camera", "controller_manager"} <= set(missing), missing
    assert "franka_ros" in missing["franka_control"] and "realsense" in missing["realsense2_camera"]
    # the Debian 12 route, with the versions a Panda and an L515 need
    assert "libfranka 0.9.2" in missing["franka_control"] and "librealsense 2.50.0" in missing["realsense2_camera"]
    assert "franka_gripper" in missing  # declared by fruitpack_hardware's package.xml
    assert "Traceback" not in out.stderr


def test_with_the_drivers_present_hw_launch_passes_roslaunchs_check(tmp_path):
    _stub_packages(tmp_path)
    env = dict(os.environ, ROS_PACKAGE_PATH=f"{tmp_path}{os.pathsep}{os.environ.get('ROS_PACKAGE_PATH', '')}")
    out = subprocess.run(
        ["fruitpack", "check-hw-launch", "--controller", "plain", "--json"],
        env=env,
        capture_output=True,
        text=True,
        timeout=180,
    )
    assert out.returncode == 0, out.stdout + out.stderr
    nodes = set(json.loads(out.stdout.strip().splitlines()[-1])["nodes"])
    assert {
        "/franka_control_node",
        "/hand_eye_publisher",
        "/velocity_controller_spawner",
        "/realsense2_camera_manager",
    } <= nodes, nodes
    # each on its machine, with franka_state_controller at 1 kHz for fruitpack's controller
    import rospkg

    path = os.path.join(rospkg.RosPack().get_path("fruitpack_hardware"), "launch", "hw.launch")
    os.environ["ROS_PACKAGE_PATH"] = env["ROS_PACKAGE_PATH"]
    try:
        cfg = roslaunch_config.load_config_default(
            [(path, ["robot_ip:=172.16.0.2", "controller:=plain", "rt_host:=127.0.0.1", "gpu_host:=localhost"])],
            None,
            verbose=False,
        )
    finally:
        os.environ["ROS_PACKAGE_PATH"] = env["ROS_PACKAGE_PATH"].split(os.pathsep, 1)[1]
    where = {n.name: cfg.machines[n.machine_name].address for n in cfg.nodes}
    assert where["franka_control_node"] == where["velocity_controller_spawner"] == "127.0.0.1"
    assert where["realsense2_camera_manager"] == "localhost"
    assert cfg.params["/franka_state_controller/publish_rate"].value == 1000
    assert cfg.params["/joint_velocity_controller/type"].value == "velocity_controllers/JointGroupVelocityController"
    assert 'name="camera_housing"' in cfg.params["/robot_description"].value  # fruitpack's URDF, not franka's
