"""Hand-eye calibration through ROS as a lab would run it, in the simulation with the camera
mounted 8.8 mm and 2.5 degrees off the nominal: calibration.launch and `fruitpack
calibrate-handeye` (the hand_eye_calibrator node's services) write a YAML within 2 mm and
0.5 degree of the true mount; sim.launch started with that YAML places the tray cells in world
within 3 mm of the truth (the nominal mount puts them 21 mm off)."""

import json
import os
import signal
import socket
import subprocess
import time

import numpy as np
import pytest

pytest.importorskip("rospkg")

from fruitpack.calibration.handeye import transform_error  # noqa: E402
from fruitpack.robot.params import (
    camera_mount_matrix,  # noqa: E402
    load_hand_eye,  # noqa: E402
)
from fruitpack.robot.transforms import (
    mount_offset_matrix,  # noqa: E402
    quaternion_to_matrix,  # noqa: E402
)

OFFSET = "[0.006, -0.004, 0.005, 0.025, -0.02, 0.03]"  # calibration.launch's default, given explicitly


def _free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Launch:
    def __init__(self, log, *args):
        self.port = _free_port()
        self.env = dict(os.environ, ROS_MASTER_URI=f"http://127.0.0.1:{self.port}")
        self.log = open(log, "w")
        self.proc = subprocess.Popen(
            ["roslaunch", "-p", str(self.port), "fruitpack_bringup", *args],
            env=self.env,
            stdout=self.log,
            stderr=subprocess.STDOUT,
            start_new_session=True,
        )

    def run(self, *cmd, timeout=600):
        return subprocess.run(list(cmd), env=self.env, capture_output=True, text=True, timeout=timeout)

    def stop(self):
        if self.proc.poll() is None:
            os.killpg(self.proc.pid, signal.SIGINT)
            try:
                self.proc.wait(timeout=30)
            except subprocess.TimeoutExpired:
                os.killpg(self.proc.pid, signal.SIGKILL)
        self.log.close()


def _call(launch, service, *args, deadline_s=120.0):
    start = time.time()
    while True:
        out = launch.run("rosservice", "call", "--wait", service, *args, timeout=180)
        if out.returncode == 0 or time.time() - start > deadline_s:
            return out.stdout + out.stderr
        time.sleep(2.0)  # not advertised yet


def test_calibrate_through_ros_then_the_tray_cells_in_world(tmp_path):
    yaml_path = tmp_path / "hand_eye_calibration.yaml"
    cal = Launch(tmp_path / "calibration.log", "calibration.launch", f"true_mount_offset:={OFFSET}")
    try:
        # before any sample: refused with a reason, and the node stays up
        assert "success: False" in (out := _call(cal, "/hand_eye_calibrator/compute")) and "at least 3" in out, out
        assert "nothing computed yet" in (out := _call(cal, "/hand_eye_calibrator/save", "path: ''")), out
        done = cal.run("fruitpack", "calibrate-handeye", "--samples", "15", "--out", str(yaml_path), "--json")
    finally:
        cal.stop()
    assert done.returncode == 0, done.stderr[-3000:] + (tmp_path / "calibration.log").read_text()[-3000:]
    result = json.loads(done.stdout.strip().splitlines()[-1])
    assert result["samples"] == 15 and result["residual_mm"] < 1.0
    c = load_hand_eye(yaml_path)
    T = np.eye(4)
    T[:3, :3] = quaternion_to_matrix(c["rotation"])
    T[:3, 3] = c["translation"]
    mm, deg = transform_error(T, camera_mount_matrix(mount_offset_matrix(json.loads(OFFSET))))
    assert mm < 2.0 and deg < 0.5, (mm, deg)

    sim = Launch(
        tmp_path / "sim.log",
        "sim.launch",
        "loop:=false",
        "count:=0",
        f"true_mount_offset:={OFFSET}",
        f"hand_eye_calibration:={yaml_path}",
    )
    try:
        checked = sim.run("fruitpack", "calibrate-handeye", "--verify", "--timeout", "120", "--json")
    finally:
        sim.stop()
    assert checked.returncode == 0, checked.stderr[-3000:] + (tmp_path / "sim.log").read_text()[-3000:]
    grid = json.loads(checked.stdout.strip().splitlines()[-1])
    assert grid["cells"] == 18 and grid["max_mm"] < 3.0 and grid["max_deg"] < 0.5, grid
