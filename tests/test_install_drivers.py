"""setup/install-drivers-debian12.sh, the real cell's drivers on Debian 12 (never run here: it
builds from source on a lab's machines). Its --dry-run plan is checked per role: the versions a
Panda and an L515 need, the real-time kernel on the rt machine only, the camera on the gpu one."""

import subprocess

import pytest

from fruitpack.launch_check import INSTALLER, driver_versions
from fruitpack.paths import REPO_ROOT

SCRIPT = REPO_ROOT / INSTALLER


def plan(*args):
    out = subprocess.run(
        ["bash", str(SCRIPT), "--dry-run", "--prefix", "/nonexistent/drivers", *args],
        capture_output=True,
        text=True,
        timeout=30,
    )
    return out.returncode, out.stdout, out.stderr


def test_the_rt_plan_builds_the_pandas_libfranka_and_franka_ros_on_the_rt_kernel():
    rc, steps, _ = plan("--role", "rt")
    assert rc == 0
    assert "--branch 0.9.2 https://github.com/frankaemika/libfranka.git" in steps  # below 0.10: the Panda
    assert "--branch 0.10.1 https://github.com/frankaemika/franka_ros.git" in steps
    assert "linux-image-rt-amd64" in steps
    for ros1 in ("pluginlib", "class_loader", "ros_control", "realtime_tools"):  # Debian's pluginlib is ROS 2's
        assert f"/{ros1}.git" in steps, ros1
    assert "librealsense" not in steps and "realsense-ros" not in steps


def test_the_gpu_plan_builds_the_l515s_last_librealsense_and_no_robot_driver():
    rc, steps, _ = plan("--role", "gpu")
    assert rc == 0
    assert "--branch v2.50.0 https://github.com/IntelRealSense/librealsense.git" in steps
    assert "--branch 2.3.2 https://github.com/IntelRealSense/realsense-ros.git" in steps
    assert "-DFORCE_RSUSB_BACKEND=ON" in steps  # no kernel patch on the rt kernel's neighbour
    assert "libfranka" not in steps and "linux-image-rt-amd64" not in steps


def test_nothing_is_changed_by_a_dry_run_and_a_bad_role_is_one_line():
    rc, steps, err = plan("--role", "all")
    assert rc == 0 and not (REPO_ROOT / "nonexistent").exists()
    assert all(line.startswith("  ") for line in steps.splitlines() if line), "every command is only printed"
    rc, _, err = plan("--role", "desk")
    assert rc == 2 and len(err.strip().splitlines()) == 1 and "rt, gpu or all" in err


@pytest.mark.parametrize("name,version", [("libfranka", "0.9.2"), ("librealsense", "2.50.0")])
def test_check_hw_launch_names_the_versions_the_installer_pins(name, version):
    assert driver_versions()[name] == version
