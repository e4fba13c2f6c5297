"""Grading in the loop (issue 33), unit tier, through a scripted cell: each held fruit is
inspected before the tray; a reject, or a fruit the inspection could not grade, is let go in the
reject area and takes no cell; a sound one goes into its cell with its best side asked up; a
fruit that can go nowhere after the inspection is carried back over the crate first."""

import json

from test_picking_loop import ScriptedCell, make_loop

from fruitpack.loop.cell import Inspection
from fruitpack.loop.errors import StepFailed
from fruitpack.loop.metrics import summarise


class GradingCell(ScriptedCell):
    def __init__(self, grades, not_gradable=(), reject_infeasible=False, **kw):
        super().__init__(**kw)
        self.grades = dict(grades)  # fruit -> grade ("reject" sets it aside); others extra_fancy
        self.not_gradable = set(not_gradable)
        self.reject_infeasible = reject_infeasible
        self.inspected, self.ups, self.bin, self.put_backs = [], [], [], []
        self.last_plan = None

    def inspect(self, grasp):
        f = grasp.target
        self.inspected.append(f)
        self.t += 4.0
        if f in self.not_gradable:
            raise StepFailed("no station frame within 5 s")
        grade = self.grades.get(f, "extra_fancy")
        found = () if grade == "extra_fancy" else ({"kind": "bruise", "diameter": 0.02},)
        return Inspection(grade, grade == "reject", (0.0, float(f) / 10, -1.0), 0.9, found, wall_s=0.03)

    def plan_dispose(self, cell, up=None):
        self.ups.append(up)
        return ("dispose", cell)

    def plan_reject(self):
        if self.reject_infeasible:
            raise StepFailed("reject area infeasible: wrist limit")
        return ("reject", None)

    def execute(self, plan):
        self.last_plan = plan
        super().execute(plan)

    def still_held(self):
        if self.last_plan is not None and self.last_plan[0] == "reject":
            self.fruit.remove(self.holding)
            self.bin.append(self.holding)
            self.last_plan = None
            return True
        if self.last_plan is not None and self.last_plan[0] == "dispose":
            self.last_plan = None
            return super().still_held()
        return self.holding is not None  # asked before a put-back: the fingers still hold it

    def put_back(self):
        self.put_backs.append(self.holding)


def _lines(path):
    return [json.loads(x) for x in path.read_text().splitlines()]


def test_rejects_go_to_the_reject_area_and_sound_fruit_into_cells_best_side_up(tmp_path):
    path = tmp_path / "attempts.jsonl"
    cell = GradingCell({1: "reject", 2: "reject", 3: "reject", 5: "fancy"}, fruit=6, cells=5)
    # three rejects in a row are no failures: the rule that stops after two would otherwise end it
    result = make_loop(cell, path, grading=True, max_consecutive_failures=2).run()
    lines = _lines(path)
    assert cell.inspected == [0, 1, 2, 3, 4, 5] and cell.bin == [1, 2, 3]
    assert [(a["placed"], a["rejected"], a["cell"]) for a in lines] == [
        (True, False, 0),
        (False, True, None),
        (False, True, None),
        (False, True, None),
        (True, False, 1),
        (True, False, 2),
    ]
    assert result.placed == 3 and lines[1]["reason"] == "rejected: graded reject"
    assert lines[5]["inspection"]["grade"] == "fancy" and lines[1]["inspection"]["reject"] is True
    # a sound fruit with a defect found has its best side asked up; one without has none to turn
    assert cell.ups == [None, None, (0.0, 0.5, -1.0)]
    m = summarise(lines, 6)
    assert m["rejected"] == 3 and sum(m["failures"].values()) == 0
    assert m["placed"] + m["rejected"] == m["attempts"] == 6
    assert "inspect" in lines[0]["state_sim_s"] and lines[0]["state_sim_s"]["inspect"] == 4.0


def test_a_fruit_the_inspection_could_not_grade_is_set_aside_not_packed(tmp_path):
    path = tmp_path / "attempts.jsonl"
    cell = GradingCell({}, not_gradable={1}, fruit=3, cells=5)
    make_loop(cell, path, grading=True).run()
    lines = _lines(path)
    assert cell.bin == [1] and [a["cell"] for a in lines] == [0, None, 1]
    assert lines[1]["rejected"] and lines[1]["inspection"] is None
    assert lines[1]["reason"] == "rejected: not graded (inspect: no station frame within 5 s)"


def test_a_reject_that_cannot_reach_the_reject_area_is_carried_back_over_the_crate(tmp_path):
    path = tmp_path / "attempts.jsonl"
    cell = GradingCell({0: "reject"}, reject_infeasible=True, fruit=2, cells=5)
    make_loop(cell, path, grading=True, max_consecutive_failures=1).run()
    lines = _lines(path)
    assert cell.put_backs == [0] and cell.bin == []
    assert not lines[0]["rejected"] and not lines[0]["placed"] and lines[0]["cell"] is None
    assert "reject area infeasible" in lines[0]["reason"] and "carried back over the crate" in lines[0]["reason"]
    assert 0 in cell.fruit  # still in the crate (max_consecutive_failures 1 ended the run)


def test_without_grading_nothing_is_inspected_and_the_dispose_is_asked_nothing_up(tmp_path):
    cell = GradingCell({0: "reject"}, fruit=2, cells=5)
    result = make_loop(cell, tmp_path / "attempts.jsonl", grading=False).run()
    assert cell.inspected == [] and cell.bin == [] and result.placed == 2
    assert cell.ups == [None, None]
