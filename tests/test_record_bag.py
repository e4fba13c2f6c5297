"""record:=true writes a rosbag of the camera, joint states, TF and the loop's decisions
(record.launch), and the bag plays back into `fruitpack detect-grasps --bag`: a grasp from its
first complete frame, the camera's pose from the bag's own TF."""

import json
import os
import signal
import subprocess
import sys
import time

import pytest

pytest.importorskip("rospkg")
rosbag = pytest.importorskip("rosbag")

from fruitpack.experiments.episode import _free_port  # noqa: E402

RECORD_S = 25.0  # wall seconds of sim.launch with the loop off: the camera runs, frames pile up


def test_a_bag_recorded_from_the_sim_plays_back_into_detect_grasps(tmp_path):
    port = _free_port()
    env = dict(os.environ, ROS_MASTER_URI=f"http://127.0.0.1:{port}")
    with open(tmp_path / "roslaunch.log", "w") as log:
        launch = subprocess.Popen(
            [
                "roslaunch",
                "-p",
                str(port),
                "fruitpack_bringup",
                "sim.launch",
                "loop:=false",
                "count:=8",
                "seed:=3",
                "record:=true",
                f"bag_dir:={tmp_path}",
            ],
            env=env,
            stdout=log,
            stderr=subprocess.STDOUT,
            start_new_session=True,
        )
        try:
            deadline = time.time() + 240.0
            while time.time() < deadline and not list(tmp_path.glob("fruitpack*.bag.active")):
                assert launch.poll() is None, (tmp_path / "roslaunch.log").read_text()[-3000:]
                time.sleep(1.0)
            time.sleep(RECORD_S)
        finally:
            os.killpg(launch.pid, signal.SIGINT)  # rosbag closes its file on SIGINT
            try:
                launch.wait(timeout=60)
            except subprocess.TimeoutExpired:
                os.killpg(launch.pid, signal.SIGKILL)
    bags = sorted(tmp_path.glob("fruitpack*.bag"))
    assert bags, (tmp_path / "roslaunch.log").read_text()[-3000:]
    with rosbag.Bag(str(bags[0])) as bag:
        topics = bag.get_type_and_topic_info().topics
        assert bag.get_compression_info().compression == "lz4"
    # recorded under the names the launch gave (the cell's relative ones, TF's global)
    for name in ("camera/color/image_raw", "camera/aligned_depth_to_color/image_raw", "joint_states", "/tf"):
        found = [t for t in topics if t.endswith(name)]
        assert found and topics[found[0]].message_count > 0, (name, sorted(topics))
    out = subprocess.run(
        [
            sys.executable,
            "-m",
            "fruitpack.cli",
            "detect-grasps",
            "--bag",
            str(bags[0]),
            "--out",
            str(tmp_path / "g"),
            "--json",
        ],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert out.returncode == 0, out.stderr[-3000:]
    result = json.loads(out.stdout.strip().splitlines()[-1])
    assert result["success"] and result["grasps"] and result["instances"] >= 3, result
