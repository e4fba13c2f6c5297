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

INSTALLER = "setup/install-drivers-debian12.sh"


def driver_versions() -> dict[str, str]:
    """The versions the installer pins (its NAME_TAG= lines, the one place they are written),
    e.g. {"libfranka": "0.9.2", "franka_ros": "0.10.1", "realsense-ros": "2.3.2"}."""
    from fruitpack.paths import REPO_ROOT, require

    text = require(REPO_ROOT / INSTALLER).read_text()
    names = {"LIBFRANKA": "libfranka", "FRANKA_ROS": "franka_ros", "LIBREALSENSE": "librealsense"}
    names["REALSENSE_ROS"] = "realsense-ros"
    return {names[k]: v.lstrip("v") for k, v in re.findall(r"^([A-Z_]+)_TAG=(\S+)$", text, flags=re.M)}


def sources() -> dict[str, str]:
    """Where each driver package comes from on Debian 12, which packages none of them."""
    v = driver_versions()
    franka = (
        f"from franka_ros {v['franka_ros']} with libfranka {v['libfranka']} (the Panda's last), built by {INSTALLER}"
    )
    return {
        "franka_control": franka,
        "franka_gripper": franka,
        "franka_description": franka,
        "realsense2_camera": f"from realsense-ros {v['realsense-ros']} (ROS 1) with librealsense {v['librealsense']} "
        f"(the last release validated with the L515), built by {INSTALLER}",
        "controller_manager": f"from ros_control (noetic-devel), built by {INSTALLER}",
        "velocity_controllers": f"from ros_controllers (noetic-devel), built by {INSTALLER}, for controller:=plain",
    }


PLUGIN_LIB = "libfruitpack_control.so"
FIND = re.compile(r"\$\(find ([A-Za-z0-9_]+)\)")


def launch_path() -> Path:
    import rospkg

    return Path(rospkg.RosPack().get_path("fruitpack_hardware")) / "launch" / "hw.launch"


def required_packages(path: Path, controller: str = "guarded") -> list[str]:
    """The run dependencies fruitpack_hardware's package.xml declares, the packages hw.launch
    finds or runs nodes from (a launch edited without its package.xml still gets checked), and
    the controller type's package."""
    text = path.read_text()
    names = set(FIND.findall(text)) | {n.get("pkg") for n in ET.fromstring(text).iter("node")}
    manifest = path.parent.parent / "package.xml"
    if manifest.exists():
        names |= {e.text.strip() for e in ET.parse(manifest).getroot().iter("exec_depend") if e.text}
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
    known = sources()
    for name in required_packages(path, controller):
        try:
            pack.get_path(name)
        except rospkg.ResourceNotFound:
            missing.append({"package": name, "from": known.get(name, "from this repository (make setup)")})
    if controller == "guarded" and not _plugin_built():
        missing.append(
            {
                "package": "fruitpack_control (its plugin)",
                "from": "not built: `make setup` builds it only where controller_interface, hardware_interface, ROS 1's "
                f"pluginlib and realtime_tools are found ({INSTALLER} builds them; then `make setup` again), "
                "or controller:=plain for supervised tests",
            }
        )
    result = {"launch": str(path), "controller": controller, "missing": missing, "nodes": []}
    if missing:
        return result
    args = [f"robot_ip:={robot_ip}", f"controller:={controller}"]
    for flag in ("--files", "--nodes"):
        out = subprocess.run(
            ["roslaunch", flag, "fruitpack_hardware", "hw.launch", *args], capture_output=True, text=True, timeout=120
        )
        if out.returncode != 0:
            raise RuntimeError(f"roslaunch {flag} hw.launch failed: {out.stderr.strip()[-2000:]}")
        if flag == "--nodes":
            result["nodes"] = out.stdout.split()
    return result
