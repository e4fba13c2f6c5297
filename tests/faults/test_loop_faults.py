"""Fault scenarios against the real pipeline (sim.launch: the MuJoCo sim node, the C++
planner, controller and cloud registration, the ONNX segmentation, the grasp network, the grid
detector, the picking loop), with tests/faults/injector.py beside it on the same master.

node_death: segmentation, grid detection, grasp detection and the planner are killed
(SIGKILL) in turn mid-pick and respawned by roslaunch. sensors: the camera freezes, stops,
sends stale or future stamps, loses camera_info, sends all-zero and all-NaN depth, one after
the other while the loop waits to capture; then the held fruit slips during a dispose (caught in
the carry by the finger width and F_ext).

Each run must show: a status naming what is down while the loop waits, no action goal to the
robot (arm trajectory, finger move or grasp) while anything is down, the loop resuming, every
attempt in attempts.jsonl once, and every fruit accounted for at the end."""

import sys
from pathlib import Path

import pytest

pytest.importorskip("rospkg")

sys.path.insert(0, str(Path(__file__).parent))
import metrics  # noqa: E402
from harness import Run  # noqa: E402
from injector import CAMERA_FAULTS, NODE_DEATH  # noqa: E402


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
    assert any(a["dependency_waits"] for a in node_death.attempts), "no attempt recorded its wait"
    node_death.check_accounting()


# What the loop's status must say while each camera fault is on.
CAMERA_STATUS = {
    "stop_camera": "no image and cloud newer than the last motion",
    "stale_camera_stamps": "s in the past",
    "future_camera_stamps": "s in the future",
    "drop_camera_info": "no camera_info",
    "zero_depth": "no valid depth point",
    "nan_depth": "no valid depth point",
    "freeze_camera": "frozen",
    "wrong_camera_encodings": "encoding",
}


@pytest.mark.parametrize("name", CAMERA_FAULTS)
def test_camera_fault_gives_a_status_and_a_safe_wait(sensors, name):
    fault = sensors.fault(name)
    waiting = fault["waiting"] or ""
    assert "camera: " in waiting and CAMERA_STATUS[name] in waiting, (fault, sensors.states_during(fault))
    # The first fault goes on during a dispose, whose last motions need no camera: from the
    # moment the loop waits for the camera. Each later one goes on while the loop waits.
    watched = dict(fault, start=fault["waiting_at"]) if name == CAMERA_FAULTS[0] else fault
    goals = sensors.goals_during(watched)
    assert not goals, f"robot commanded during {name} ({fault}): {goals}"


def test_a_covered_tray_marker_gives_a_status_and_a_safe_wait(sensors):
    fault = sensors.fault("hide_tray_marker")
    waiting = fault["waiting"] or ""
    assert waiting.startswith("waiting: tray grid: ") and "not visible" in waiting, fault
    # the motion to the grid view may still be under way when the marker is covered
    watched = dict(fault, start=fault["waiting_at"])
    assert not sensors.goals_during(watched), sensors.goals_during(watched)
    later = [line for t, line in sensors.report["states"] if t > fault["end"] and line == "generate_grasps"]
    assert later, "the loop did not go on once the marker was seen again"


@pytest.mark.parametrize("name", ["estop", "stop_joint_states"])
def test_a_stop_mid_motion_ramps_to_rest_within_the_bound_and_the_loop_waits_and_goes_on(sensors, name):
    fault = sensors.fault(name)
    assert fault.get("stop_reason"), fault
    assert ("e-stop" if name == "estop" else "stale") in fault["stop_reason"], fault
    assert 0 < fault["stop_ms"] <= fault["stop_bound_ms"] + 1e-6, fault
    assert "stop_distance_mm" in fault, fault
    metrics.worst(
        "stop time after a fault (ROS)", fault["stop_ms"], "ms", f"{name}: bound {fault['stop_bound_ms']:.1f} ms"
    )
    metrics.worst("stop distance after a fault (ROS)", fault["stop_distance_mm"], "mm", f"{name}: TCP")
    waiting = fault["waiting"] or ""
    assert ("e-stop is set" if name == "estop" else "/joint_states is down") in waiting, fault
    assert not sensors.goals_during(dict(fault, start=fault["start"] + 0.5)), sensors.goals_during(fault)
    later = [t for t, line in sensors.report["states"] if t > fault["end"] and "resumed after" in line]
    assert later, "the loop did not go on"


def test_a_slip_during_disposal_is_caught_in_the_carry_and_the_loop_goes_on(sensors):
    assert not sensors.report["errors"], sensors.report["errors"]
    sensors.fault("slip_held_fruit")
    # the fingers lose their friction on the held fruit: the dispose's watch stops the arm
    slipped = [a for a in sensors.attempts if "slipped in the carry" in a["reason"]]
    assert slipped, [a["reason"] for a in sensors.attempts]
    assert slipped[0]["dropped"] == ("the fruit fell" in slipped[0]["reason"]), slipped[0]
    assert not slipped[0]["placed"]
    assert [a for a in sensors.attempts if a["index"] > slipped[0]["index"]], "no attempt after the drop"
    sensors.check_accounting()
