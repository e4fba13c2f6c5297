"""Every service and action of the pipeline with malformed requests (tests/faults/malformed.py
against sim.launch with the loop off): each answered with success=false and a reason, every
node still up after all of them, and the arm and fingers not moved."""

import json
import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("rospkg")

from fruitpack.experiments.episode import _free_port  # noqa: E402

CHECKER = Path(__file__).with_name("malformed.py")
sys.path.insert(0, str(CHECKER.parent))
from malformed import action_cases, service_cases  # noqa: E402

CASES = [f"{name} {case}" for name, case, _ in service_cases()] + [
    f"{name} {case}" for name, case, _ in action_cases([0.0] * 7)
]


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    out = tmp_path_factory.mktemp("malformed")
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
                [sys.executable, str(CHECKER), str(path)], env=env, capture_output=True, text=True, timeout=600
            )
        finally:
            os.killpg(launch.pid, signal.SIGINT)
            try:
                launch.wait(timeout=30)
            except subprocess.TimeoutExpired:
                os.killpg(launch.pid, signal.SIGKILL)
    assert path.exists(), f"no report: {done.stdout[-2000:]} {done.stderr[-3000:]}"
    return json.loads(path.read_text())


@pytest.mark.parametrize("case", CASES)
def test_malformed_request_is_refused_with_a_reason_and_the_node_stays_up(report, case):
    found = [r for r in report["results"] if f"{r['target']} {r['case']}" == case]
    assert found, f"{case} was not sent"
    r = found[0]
    assert r["success"] is False, r
    assert len(r["reason"]) >= 5, r
    assert r["node_up"], r


def test_after_every_malformed_request_all_nodes_answer_and_nothing_moved(report):
    assert report["nodes_down"] == [], report["nodes_down"]
    assert report["arm_motion_rad"] < 1e-3, report["arm_motion_rad"]
    assert report["finger_motion_m"] < 1e-3, report["finger_motion_m"]
