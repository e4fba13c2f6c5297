"""Fault scenarios against the real pipeline (sim.launch: the MuJoCo sim node, the C++
planner, controller and cloud registration, the ONNX segmentation, the grasp network, the grid
detector, the picking loop), with tests/faults/injector.py beside it on the same master.

node_death: segmentation, grid detection, grasp detection and the planner are killed
(SIGKILL) in turn mid-pick and respawned by roslaunch. sensors: the camera freezes, stops,
sends stale or future stamps, loses camera_info, sends all-zero and all-NaN depth, one after
the other while the loop waits to capture; then the held fruit slips during a dispose.

Each run must show: a status naming what is down while the loop waits, no action goal to the
robot (arm trajectory, finger move or grasp) while anything is down, the loop resuming, every
attempt in attempts.jsonl once, and every fruit accounted for at the end."""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("rospkg")

from fruitpack.loop.episode import _free_port, read_jsonl, run_episode  # noqa: E402

INJECTOR = Path(__file__).with_name("injector.py")
sys.path.insert(0, str(INJECTOR.parent))
from injector import CAMERA_FAULTS, NODE_DEATH  # noqa: E402

EPISODE_LIMIT_S = 900.0
# A goal sent just before a fault began can be seen this much later, and the loop's own probe
# can find a node back this much before the injector's does.
MARGIN_S = 0.3


class Run:
    def __init__(self, plan, out: Path, count: int, seed: int):
        self.out = out
        port = _free_port()
        report = out / "report.json"
        env = dict(os.environ, ROS_MASTER_URI=f"http://127.0.0.1:{port}")
        with open(out / "injector.log", "w") as log:
            inj = subprocess.Popen([sys.executable, str(INJECTOR), plan, str(report)], env=env, stdout=log,
                                   stderr=subprocess.STDOUT)
            try:
                self.summary = run_episode("apple", count, seed, out, timeout_s=EPISODE_LIMIT_S, port=port)
            finally:
                try:
                    inj.wait(timeout=20)
                except subprocess.TimeoutExpired:
                    inj.kill()
        self.report = json.loads(report.read_text()) if report.exists() else {"errors": ["no report"], "faults": [],
                                                                             "states": [], "goals": []}
        self.attempts = read_jsonl(out / "attempts.jsonl")
        self.count = count

    def fault(self, name):
        found = [f for f in self.report["faults"] if f["fault"] == name]
        assert found, f"{name} was never injected: {self.report['errors']}\n{self.tail()}"
        return found[0]

    def goals_during(self, fault):
        end = fault["end"] - MARGIN_S if fault["end"] is not None else float("inf")
        return [g for g in self.report["goals"] if fault["start"] + MARGIN_S < g[0] < end]

    def states_during(self, fault):
        end = fault["end"] if fault["end"] is not None else float("inf")
        return [line for t, line in self.report["states"] if fault["start"] <= t <= end + 1.0]

    def tail(self):
        log = self.out / "roslaunch.log"
        return log.read_text()[-3000:] if log.exists() else ""

    def check_accounting(self):
        """attempts.jsonl holds each attempt once, as the loop counted them, and every fruit
        is in a cell, in the crate, or recorded as dropped."""
        s = self.summary
        assert s["finished"], f"the loop did not finish: {s['stop_reason']}\n{self.tail()}"
        indices = [a["index"] for a in self.attempts]
        assert indices == list(range(len(indices))), indices
        truth = [t for t in read_jsonl(self.out / "truth.jsonl") if t.get("event") == "attempt"]
        assert len(truth) == len(self.attempts), (len(truth), len(self.attempts))
        dropped = sum(a["dropped"] for a in self.attempts)
        assert s["placed_in_cells"] + s["left_in_crate"] + s["dropped_outside"] == self.count, s
        assert s["dropped_outside"] <= dropped, (s, dropped)


@pytest.fixture(scope="module")
def node_death(tmp_path_factory):
    return Run("node_death", tmp_path_factory.mktemp("node_death"), count=3, seed=0)


@pytest.fixture(scope="module")
def sensors(tmp_path_factory):
    return Run("sensors", tmp_path_factory.mktemp("sensors"), count=3, seed=0)


@pytest.mark.parametrize("node", [n for _, _, n, _ in NODE_DEATH])
def test_node_killed_mid_pick_the_loop_waits_commands_nothing_and_resumes(node_death, node):
    fault = node_death.fault(f"kill {node}")
    assert fault["end"] is not None, f"{node} never came back\n{node_death.tail()}"
    goals = node_death.goals_during(fault)
    assert not goals, f"robot commanded while {node} was down ({fault}): {goals}"
    waits = [line for line in node_death.states_during(fault) if "waiting:" in line]
    # a node killed while nothing needed it may be back before the loop looked (then no wait)
    if waits:
        assert any(fault["dependency"] in line for line in waits), waits
    later = [t for t, line in node_death.report["states"] if t > fault["end"]]
    assert later, f"the loop did not go on after {node} came back"


def test_node_death_every_attempt_recorded_once_and_every_fruit_accounted_for(node_death):
    assert not node_death.report["errors"], node_death.report["errors"]
    waited = [line for _, line in node_death.report["states"] if "waiting:" in line]
    assert waited, "no kill made the loop wait"
    assert node_death.summary["placed"] >= 2, node_death.summary
    node_death.check_accounting()


@pytest.mark.parametrize("name", CAMERA_FAULTS)
def test_camera_fault_gives_a_status_and_a_safe_wait(sensors, name):
    fault = sensors.fault(name)
    assert fault["waiting"] and "camera: " in fault["waiting"], (fault, sensors.states_during(fault))
    # The first fault goes on during a dispose, whose last motions need no camera: from the
    # moment the loop waits for the camera. Each later one goes on while the loop waits.
    watched = dict(fault, start=fault["waiting_at"]) if name == CAMERA_FAULTS[0] else fault
    goals = sensors.goals_during(watched)
    assert not goals, f"robot commanded during {name} ({fault}): {goals}"


def test_a_slip_during_disposal_is_a_drop_and_the_loop_goes_on(sensors):
    assert not sensors.report["errors"], sensors.report["errors"]
    sensors.fault("slip_held_fruit")
    slipped = [a for a in sensors.attempts if a["dropped"]]
    assert slipped and slipped[0]["reason"] == "dropped during disposal", sensors.attempts
    assert [a for a in sensors.attempts if a["index"] > slipped[0]["index"]], "no attempt after the drop"
    sensors.check_accounting()
