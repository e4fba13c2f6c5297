"""Task faults: a full tray and an empty crate through the real pipeline (sim.launch, the
grid detector and segmentation deciding), and no grasp from any view through the state machine
(every view and next-best-view tried, nothing commanded but the views). Each ends the loop
with its reason and without a grasp; the slip during disposal is in test_loop_faults.py."""

import sys
from pathlib import Path

import pytest

from fruitpack.loop.cell import PickingCell, ViewPick
from fruitpack.loop.cycle import LoopRules
from fruitpack.loop.errors import NothingGraspable
from fruitpack.loop.picking_loop import PickingLoop

sys.path.insert(0, str(Path(__file__).parent))

GRASP_GOALS = ("/franka_gripper/grasp/goal",)


@pytest.fixture(scope="module")
def ros():
    pytest.importorskip("rospkg")
    from harness import Run

    return Run


def test_a_full_tray_ends_the_loop_before_any_grasp(ros, tmp_path):
    run = ros("watch", tmp_path, count=2, seed=4, layout="tray_full")
    assert run.summary["stop_reason"] == "the tray grid is full", (run.summary, run.tail())
    assert run.attempts == []
    assert not [g for g in run.report["goals"] if g[1] in GRASP_GOALS]
    assert run.summary["left_in_crate"] == 2, run.summary  # the crate's fruit untouched


@pytest.mark.long_fault
def test_a_fruit_knocked_out_of_its_cell_is_caught_by_the_tray_check_and_its_cell_filled_again(ros, tmp_path):
    """One free cell; the first fruit placed there is knocked off the tray as the loop returns.
    Before the loop calls the tray full it looks again: the cell shows no fruit, the second
    apple fills it, and the tray ends full by the sim's truth (the knocked one on the table)."""
    run = ros("knock", tmp_path, count=2, seed=4, layout="tray_one_free", extra_args=("max_placed:=18",))
    assert not run.report["errors"], run.report["errors"]
    run.fault("knock_placed_fruit_off")
    placed = [a for a in run.attempts if a["placed"]]
    assert len(placed) == 2 and placed[0]["cell"] == placed[1]["cell"], run.attempts
    cell = placed[0]["cell"]
    checks = [line for _, line in run.report["states"] if line.startswith("check_tray: ")]
    assert any(f"cells [{cell}] show no fruit: filling [{cell}] again" in line for line in checks), checks
    # the crate is empty then: the loop ends on that (its segmentation comes before the grid)
    assert run.summary["stop_reason"] == "no graspable fruit from any view", run.summary
    where = {f["id"]: f["location"] for f in run.report["fruit"]}
    assert sorted(where[i] for i in (0, 1)) == ["table", "tray"], where  # one knocked off, one in the cell


def test_an_empty_crate_ends_the_loop_with_nothing_graspable(ros, tmp_path):
    run = ros("watch", tmp_path, count=0, seed=4, extra_args=("max_placed:=18",))
    assert run.summary["stop_reason"] == "no graspable fruit from any view", (run.summary, run.tail())
    assert run.attempts == []
    assert not [g for g in run.report["goals"] if g[1] in GRASP_GOALS + ("/franka_gripper/move/goal",)]
    seen = [line for _, line in run.report["states"] if "no fruit segmented" in line]
    assert seen, run.report["states"]


class NoGraspCell(PickingCell):
    """Fruit segmented in every view, no grasp on any: each view and next-best-view choice is
    looked from once, and nothing but the views is commanded."""

    views = ("top", "crate_far", "crate_near")

    def __init__(self):
        self.moves, self.grasp_calls, self.nbv_calls = [], 0, 0

    def go_to_view(self, view):
        self.moves.append(view)

    def capture(self):
        return {}

    def segment(self, obs):
        return [1, 2]

    def detect_grid(self, obs):
        return [0, 1, 2]

    def grasps(self, obs, seg):
        self.grasp_calls += 1
        raise NothingGraspable("no grasp: every candidate hits the crate")

    def next_view(self, obs, seg, visited):
        self.nbv_calls += 1
        return ViewPick(f"nbv_{self.nbv_calls}", list_view="crate_far", policy="gain", reason="test")

    def execute(self, plan):
        raise AssertionError("nothing may be executed")

    def close_gripper(self):
        raise AssertionError("the gripper may not close")


def test_no_grasp_from_any_view_ends_the_loop_after_every_view_with_nothing_executed():
    cell = NoGraspCell()
    rules = LoopRules(
        max_placed=18,
        max_candidates=5,
        min_grasp_score=0.0,
        max_nbv_views=2,
        max_consecutive_failures=0,
        max_nudges=0,
        approach_retries=0,
    )
    result = PickingLoop(cell, rules).run()
    assert result.stop_reason == "no graspable fruit from any view"
    assert result.attempts == []
    assert cell.moves == ["top", "nbv_1", "nbv_2", "crate_far", "crate_near"], cell.moves
    assert cell.grasp_calls == 5
    # Both next-best-view steps came after the last (no) attempt: they are kept for the summary.
    assert [s["view"] for s in result.unattempted_nbv] == ["nbv_1", "nbv_2"]
