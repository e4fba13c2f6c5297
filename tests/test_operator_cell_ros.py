"""The operator's cell on one running sim in field realism (sim.launch, loop off), where the
tray stands off workcell.yaml by a few millimetres and degrees as in a real cell. In file order
(the last kills a node):

- `fruitpack measure-workcell --tray --write` finds the tray's true pose from its cells (the
  grid detector's, through the calibrated camera) and writes it into a copy of workcell.yaml;
- rviz (tests/rviz_check.py, on Xvfb): the loop's state shows as a caption, and the workcell
  display puts the table and the crate on screen and goes blank when its markers are deleted;
- /diagnostics (tests/diagnostics_check.py): every node reports OK through rosdiagnostic, and
  a killed node shows STALE or ERROR within 2 s (the aggregator's 1.5 s stale timeout and its
  0.5 s report).
"""

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

pytest.importorskip("rospkg")
pytest.importorskip("diagnostic_updater")

from fruitpack import paths  # noqa: E402
from fruitpack.experiments.episode import _free_port, _stop_launch  # noqa: E402
from fruitpack.sim.realism import draw_cell  # noqa: E402
from fruitpack.workcell import tray  # noqa: E402

# This seed's tray stands 4.8 mm and 2.0 deg off workcell.yaml, and its camera mount is off the
# nominal calibration by 0.7 mm at 0.5 m (seed 2's by 7 mm: its tray measured 8.4 mm off, as good
# as an uncalibrated camera sees it, so calibrate first).
FRUIT, COUNT, SEED = "apple", 3, 1
DIAGNOSTICS = Path(__file__).with_name("diagnostics_check.py")
RVIZ = Path(__file__).with_name("rviz_check.py")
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
    "grading",
    "workcell_markers",
}


@pytest.fixture(scope="module")
def cell(tmp_path_factory):
    out = tmp_path_factory.mktemp("operator_cell")
    port = _free_port()
    env = dict(os.environ, ROS_MASTER_URI=f"http://127.0.0.1:{port}")
    args = [f"fruit:={FRUIT}", f"count:={COUNT}", f"seed:={SEED}", "realism:=field", "loop:=false"]
    with open(out / "roslaunch.log", "w") as log:
        launch = subprocess.Popen(
            ["roslaunch", "-p", str(port), "fruitpack_bringup", "sim.launch", *args],
            env=env,
            stdout=log,
            stderr=subprocess.STDOUT,
            start_new_session=True,
        )
        try:
            yield env, out
        finally:
            _stop_launch(launch)


def test_measure_workcell_writes_the_trays_true_pose(cell):
    env, out = cell
    yaml_path = out / "workcell.yaml"
    shutil.copy(paths.DESCRIPTION_CONFIG / "workcell.yaml", yaml_path)
    done = subprocess.run(
        ["fruitpack", "measure-workcell", "--tray", "--write", "--json", "--yaml", str(yaml_path), "--timeout", "240"],
        env=env,
        capture_output=True,
        text=True,
        timeout=400,
    )
    assert done.returncode == 0, done.stderr[-3000:]
    result = json.loads(done.stdout.strip().splitlines()[-1])
    draw = draw_cell(FRUIT, COUNT, SEED)
    truth = draw.true_tray()
    # what the uncalibrated mount alone moves a point 0.5 m in front of the camera
    mount_mm = np.linalg.norm((draw.camera_mount @ [0, 0, 0.5, 1.0])[:2]) * 1e3
    nominal = tray()
    written = yaml.safe_load(yaml_path.read_text())["tray"]
    error_mm = np.linalg.norm(np.asarray(written["center"]) - truth.center_xy) * 1e3
    nominal_mm = np.linalg.norm(nominal.center_xy - truth.center_xy) * 1e3
    error_deg = abs(np.degrees(written["yaw"] - truth.yaw))
    # the camera's own calibration error is in every cell it sees
    assert error_mm < mount_mm + 1.5 and error_deg < 0.5, (error_mm, mount_mm, error_deg, result)
    assert nominal_mm > 4.0 and abs(np.degrees(nominal.yaw - truth.yaw)) > 1.5  # the test means something
    assert error_mm < nominal_mm / 2
    assert result["tray"]["points"] >= 12 and result["written"]


def test_rviz_shows_the_workcell_and_the_loops_state(cell):
    env, out = cell
    report_path = out / "rviz.json"
    done = subprocess.run(
        [sys.executable, str(RVIZ), str(report_path), str(out)], env=env, capture_output=True, text=True, timeout=400
    )
    assert report_path.exists(), done.stderr[-3000:]
    report = json.loads(report_path.read_text())
    assert report["caption"] and report["caption"].split("\n")[0] == "GO_TO_VIEW", report
    assert report["rviz_alive"], report
    with_wc, without = report["with_workcell"], report["without_workcell"]
    assert with_wc["table"] > 0.05 and with_wc["crate"] > 0.002, report
    assert without["table"] < 0.2 * with_wc["table"], report  # the table was the workcell display's


@pytest.fixture(scope="module")
def report(cell):
    env, out = cell
    path = out / "report.json"
    done = subprocess.run(
        [sys.executable, str(DIAGNOSTICS), str(path), "grid_detector"],
        env=env,
        capture_output=True,
        text=True,
        timeout=420,
    )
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
