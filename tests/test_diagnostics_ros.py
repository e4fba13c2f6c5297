"""The cell's /diagnostics on a running sim (sim.launch, loop off; tests/diagnostics_check.py):
every node reports OK through rosdiagnostic, and a killed node shows STALE or ERROR within 2 s
(the aggregator's 1.5 s stale timeout and its 0.5 s report)."""

import json
import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("rospkg")
pytest.importorskip("diagnostic_updater")

from fruitpack.experiments.episode import _free_port  # noqa: E402

CHECKER = Path(__file__).with_name("diagnostics_check.py")
NODES = {
    "fruitpack_sim",
    "planner",
    "controller",
    "cloud_registration",
    "cloud_fusion",
    "collision_scoring",
    "segmentation",
    "grid_detector",
    "next_best_view",
    "grasp_detector",
    "workcell_markers",
}


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    out = tmp_path_factory.mktemp("diagnostics")
    port = _free_port()
    env = dict(os.environ, ROS_MASTER_URI=f"http://127.0.0.1:{port}")
    path = out / "report.json"
    with open(out / "roslaunch.log", "w") as log:
        launch = subprocess.Popen(
            ["roslaunch", "-p", str(port), "fruitpack_bringup", "sim.launch", "loop:=false", "count:=3", "seed:=1"],
            env=env,
            stdout=log,
            stderr=subprocess.STDOUT,
            start_new_session=True,
        )
        try:
            done = subprocess.run(
                [sys.executable, str(CHECKER), str(path), "grid_detector"],
                env=env,
                capture_output=True,
                text=True,
                timeout=420,
            )
        finally:
            os.killpg(launch.pid, signal.SIGINT)
            try:
                launch.wait(timeout=30)
            except subprocess.TimeoutExpired:
                os.killpg(launch.pid, signal.SIGKILL)
    assert path.exists(), f"no report: {done.stdout[-2000:]} {done.stderr[-3000:]}"
    return json.loads(path.read_text())


def test_every_node_reports_ok_through_rosdiagnostic(report):
    assert report["ok_after_s"] is not None, report
    assert set(report["nodes"]) == {f"/fruitpack/{n}" for n in NODES}, report["nodes"]
    assert all(level == 0 for level in report["nodes"].values()), report["nodes"]
    leaves = [line for line in report["listing"] if line.startswith("[")]
    assert leaves and all(line.startswith("[  OK   ]") for line in leaves), report["listing"]
    for node in NODES:  # every node has at least one check in the listing
        assert any(f"/fruitpack/{node}/" in line for line in leaves), node


def test_a_killed_node_is_stale_or_in_error_within_two_seconds(report):
    assert report["down_level"] in (2, 3), report
    assert report["down_after_s"] <= 2.0, report


def test_rviz_gets_the_workcell_from_the_pipelines_yaml(report):
    from fruitpack.workcell import static_boxes

    assert report["workcell_markers"] == sorted(name for name, _, _ in static_boxes()), report["workcell_markers"]
