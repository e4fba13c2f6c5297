"""`fruitpack check-hw-launch`: which packages hw.launch needs and which of them this machine
lacks, each with where it comes from, before roslaunch's own check (which stops at the first
missing package with a bare "Resource not found"). With everything present it runs that
check (`roslaunch --files` and `--nodes`) and lists the nodes per machine."""

from __future__ import annotations

import os
import re
import subprocess
import xml.etree.ElementTree as ET
from pathlib import Path

SOURCES: dict[str, str] = {
    "franka_control": "from franka_ros (frankaemika/franka_ros with a libfranka matching the robot's system version; "
    "Noetic on Ubuntu 20.04: apt install ros-noetic-franka-ros)",
    "franka_gripper": "from franka_ros (as franka_control)",
    "franka_description": "from franka_ros (as franka_control)",
    "realsense2_camera": "from the realsense-ros ROS 1 wrapper with librealsense2 (apt install ros-noetic-realsense2-camera)",
    "controller_manager": "from ros_control (apt install ros-noetic-controller-manager)",
    "velocity_controllers": "from ros_controllers (apt install ros-noetic-velocity-controllers), for controller:=plain",
}
PLUGIN_LIB = "libfruitpack_control.so"
FIND = re.compile(r"\$\(find ([A-Za-z0-9_]+)\)")


def launch_path() -> Path:
    import rospkg

    return Path(rospkg.RosPack().get_path("fruitpack_bringup")) / "launch" / "hw.launch"


def required_packages(path: Path, controller: str = "guarded") -> list[str]:
    """Packages hw.launch finds or runs nodes from, and the controller type's package."""
    text = path.read_text()
    names = set(FIND.findall(text)) | {n.get("pkg") for n in ET.fromstring(text).iter("node")}
    names.add("fruitpack_control")
    if controller == "plain":
        names.add("velocity_controllers")
    return sorted(n for n in names if n)


def _plugin_built() -> bool:
    prefixes = os.environ.get("CMAKE_PREFIX_PATH", "").split(os.pathsep)
    return any((Path(p) / "lib" / PLUGIN_LIB).exists() for p in prefixes if p)


def check(controller: str = "guarded", robot_ip: str = "172.16.0.2") -> dict:
    import rospkg

    if controller not in ("guarded", "plain"):
        raise ValueError("controller is guarded or plain")
    path = launch_path()
    pack = rospkg.RosPack()
    missing = []
    for name in required_packages(path, controller):
        try:
            pack.get_path(name)
        except rospkg.ResourceNotFound:
            missing.append({"package": name, "from": SOURCES.get(name, "from this repository (make setup)")})
    if controller == "guarded" and not _plugin_built():
        missing.append(
            {
                "package": "fruitpack_control (its plugin)",
                "from": "not built: `make setup` builds it only only where controller_interface, hardware_interface, pluginlib and "
                "realtime_tools are installed (apt install ros-noetic-ros-control ros-noetic-realtime-tools), "
                "then rebuilt; or controller:=plain for supervised tests",
            }
        )
    result = {"launch": str(path), "controller": controller, "missing": missing, "nodes": []}
    if missing:
        return result
    args = [f"robot_ip:={robot_ip}", f"controller:={controller}"]
    for flag in ("--files", "--nodes"):
        out = subprocess.run(
            ["roslaunch", flag, "fruitpack_bringup", "hw.launch", *args], capture_output=True, text=True, timeout=120
        )
        if out.returncode != 0:
            raise RuntimeError(f"roslaunch {flag} hw.launch failed: {out.stderr.strip()[-2000:]}")
        if flag == "--nodes":
            result["nodes"] = out.stdout.split()
    return result
