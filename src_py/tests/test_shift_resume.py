"""`fruitpack shift --resume` without ROS: what a resume asks of sim.launch from the journal
(the restart point, the tray, a swap first or not) and attempts.jsonl cut to match; a resume of
another shift, or a fresh shift over an old one, refused before anything runs."""

import json

import pytest

from fruitpack.experiments.shift import SPEC, _restart_args, run_shift
from fruitpack.experiments.shift_journal import ShiftJournal


def attempts(path, n):
    path.write_text("".join(json.dumps({"index": i, "placed": True, "tray": 0}) + "\n" for i in range(n)))


def test_a_shift_killed_mid_tray_restarts_it_from_its_start_with_its_attempts_cut(tmp_path):
    j = ShiftJournal(tmp_path / "shift.jsonl")
    j.write("batch", fruit_ids=list(range(15)), seed=0)
    j.write("tray_start", tray=0, snapshot="states/state_000.json", attempts=0)
    j.write("tray_done", tray=0, placed=list(range(3)), elsewhere=[], snapshot="states/state_001.json", attempts=4)
    j.write("tray_start", tray=1, snapshot="states/state_002.json", attempts=4)
    attempts(tmp_path / "attempts.jsonl", 7)
    args = _restart_args(j, tmp_path, trays=3)
    assert args == [f"shift_resume:={tmp_path / 'states/state_002.json'}", "shift_resume_swap:=false", "shift_tray:=1"]
    assert len((tmp_path / "attempts.jsonl").read_text().splitlines()) == 4


def test_after_a_trays_end_the_resume_swaps_first_unless_it_was_the_last(tmp_path):
    j = ShiftJournal(tmp_path / "shift.jsonl")
    j.write("batch", fruit_ids=list(range(15)), seed=0)
    j.write("tray_start", tray=0, snapshot="s0.json", attempts=0)
    j.write("tray_done", tray=0, placed=[0, 1], elsewhere=[], snapshot="s1.json", attempts=2)
    attempts(tmp_path / "attempts.jsonl", 3)
    swap_first = [f"shift_resume:={tmp_path / 's1.json'}", "shift_resume_swap:=true", "shift_tray:=1"]
    assert _restart_args(j, tmp_path, trays=2) == swap_first
    # the shift's last tray done: the sim stands as it was and the operator only writes the end
    assert _restart_args(j, tmp_path, trays=1)[1] == "shift_resume_swap:=false"
    j.write("shift_done", locations={})
    assert _restart_args(j, tmp_path, trays=1) is None


def test_a_resume_of_another_shift_or_a_fresh_one_over_an_old_one_is_refused(tmp_path):
    spec = dict(fruit="apple", count=15, seed=3, trays=2, per_tray=18, realism="field")
    (tmp_path / SPEC).write_text(json.dumps(spec))
    with pytest.raises(RuntimeError, match="holds a shift already"):
        run_shift("apple", 15, 3, 2, tmp_path)
    with pytest.raises(RuntimeError, match=r"different shift \(seed 3 -> 4\)"):
        run_shift("apple", 15, 4, 2, tmp_path, resume=True)
    with pytest.raises(RuntimeError, match="holds no shift to resume"):
        run_shift("apple", 15, 3, 2, tmp_path / "empty", resume=True)


def test_a_finished_shift_resumed_is_summarised_again_with_its_report(tmp_path):
    from test_shift_operator import SCENE, attempt, fruit_at

    from fruitpack.experiments.shift_operator import ShiftOperator, true_tray

    fruit, count, seed, realism = SCENE
    spec = dict(fruit=fruit, count=count, seed=seed, trays=1, per_tray=2, realism=realism)
    (tmp_path / SPEC).write_text(json.dumps(spec))
    op = ShiftOperator(ShiftJournal(tmp_path / "shift.jsonl"), *SCENE, trays=1, clock=lambda: 0.0)
    op.start(range(count), "s0.json")
    t = true_tray(*SCENE, 0)
    cells = t.fruit_cells()
    truth = [fruit_at(t, 0, cells[0], dx_mm=4.0), fruit_at(t, 1, cells[1], dx_mm=6.0)]
    truth += [{"id": i, "location": "crate", "position": [0.5, 0.0, 0.05]} for i in range(2, count)]
    lines = [attempt(t, cells[0], 0), attempt(t, cells[1], 0)]
    (tmp_path / "attempts.jsonl").write_text("".join(json.dumps(a) + "\n" for a in lines))
    op.on_state("wait_tray", truth, lines, "s1.json")
    op.finish(truth[2:])
    kept = []
    s = run_shift(fruit, count, seed, 1, tmp_path, realism=realism, per_tray=2, resume=True, on_resume=kept.extend)
    assert len(kept) == 2  # a progress bar starts from the shift's placed fruit, not from 0
    assert (s["trays_completed"], s["stop_reason"], s["accounting_balanced"]) == (1, "finished before", True)
    assert s["per_tray"][0]["in_cells"] == 2 and s["placement_error_mm"] == pytest.approx(5.0)
    assert s["fruit_per_tray"] == 2 and s["attempts"] == 2
    assert "| 0 | 2 | 0 | 0 | 6.0 mm |" in (tmp_path / "report.md").read_text()


def test_a_graded_shift_reports_its_sorting_with_denominators(tmp_path):
    from test_shift_operator import SCENE, attempt, fruit_at

    from fruitpack.experiments.shift_operator import ShiftOperator, true_tray

    fruit, count, seed, realism = SCENE
    spec = dict(fruit=fruit, count=count, seed=seed, trays=1, per_tray=2, realism=realism, grading=True)
    (tmp_path / SPEC).write_text(json.dumps(spec))
    op = ShiftOperator(ShiftJournal(tmp_path / "shift.jsonl"), *SCENE, trays=1, clock=lambda: 0.0)
    op.start(range(count), "s0.json")
    t = true_tray(*SCENE, 0)
    cells = t.fruit_cells()
    marks = dict(grade="fancy", defective=True, best_side_up=True)
    truth = [dict(fruit_at(t, 0, cells[0]), **marks), dict(fruit_at(t, 1, cells[1]), **marks)]
    truth[1]["best_side_up"] = False
    truth += [
        dict(id=2, location="reject", position=[0.45, 0.56, 0.05], grade="reject", defective=True, best_side_up=False)
    ]
    truth += [{"id": i, "location": "crate", "position": [0.5, 0.0, 0.05]} for i in range(3, count)]
    lines = [attempt(t, cells[0], 0), attempt(t, cells[1], 0)]
    (tmp_path / "attempts.jsonl").write_text("".join(json.dumps(a) + "\n" for a in lines))
    op.on_state("wait_tray", truth, lines, "s1.json")
    op.finish(truth[2:])
    s = run_shift(fruit, count, seed, 1, tmp_path, realism=realism, per_tray=2, resume=True, grading=True)
    assert (s["rejected"], s["defect_recall"], s["defect_precision"], s["rejects_in_tray"]) == (1, 1.0, 1.0, 0)
    assert s["best_side_up_share"] == pytest.approx(0.5) and s["grading"] is True
    report = (tmp_path / "report.md").read_text()
    assert "rejects in a tray cell: 0" in report and "50.0% [" in report and "of the 2 with a defect" in report


def test_the_loops_own_catches_are_counted_from_its_attempts():
    from fruitpack.experiments.shift import loop_events

    lines = [
        {"placed": True, "cell": 1, "tray": 0, "dropped": False, "reason": "placed"},
        {
            "placed": False,
            "cell": None,
            "tray": 0,
            "dropped": False,
            "reason": "execute_dispose: slipped in the carry (x): put back into the crate",
        },
        {
            "placed": False,
            "cell": None,
            "tray": 0,
            "dropped": True,
            "reason": "execute_dispose: slipped in the carry (y): the fruit fell",
        },
        {"placed": True, "cell": 1, "tray": 0, "dropped": False, "reason": "placed"},  # cell 1 again
        {"placed": True, "cell": 1, "tray": 1, "dropped": False, "reason": "placed"},  # another tray's cell 1
    ]
    assert loop_events(lines) == {"slips_caught": 2, "slips_put_back": 1, "cells_filled_again": 1}
