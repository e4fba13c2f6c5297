"""The simulated packer of a shift (fruitpack.experiments.shift_operator): trays checked against
the loop's cells on the true tray, swaps and refills journalled, the shift's accounting
balanced, and a resumed operator where the journal left it."""

import numpy as np
import pytest

from fruitpack.experiments.accounting import shift_summary
from fruitpack.experiments.shift_journal import ShiftJournal
from fruitpack.experiments.shift_operator import REFILL, STOP, SWAP, ShiftOperator, true_tray

SCENE = ("apple", 15, 5, "field")


def fruit_at(t, fid, cell, dx_mm=0.0):
    p = t.cell_center_world(*cell) + t.rotation() @ np.array([dx_mm / 1e3, 0.0, 0.04])
    return {"id": fid, "location": "tray", "position": p.tolist()}


def attempt(t, cell, tray):
    r, c = cell
    return {"placed": True, "cell": r * t.cols + c, "tray": tray}


def test_a_two_tray_shift_is_checked_on_the_true_trays_and_balances(tmp_path):
    journal = ShiftJournal(tmp_path / "shift.jsonl")
    op = ShiftOperator(journal, *SCENE, trays=2)
    op.start(range(15))
    t0 = true_tray(*SCENE, 0)
    cells = t0.fruit_cells()
    # Tray 0: four placed, one of them 50 mm off its cell's centre (out of its 42.5 mm half pitch),
    # one fruit dropped on the floor on the way.
    truth = [fruit_at(t0, i, cells[i], dx_mm=3.0) for i in range(3)] + [fruit_at(t0, 3, cells[3], dx_mm=50.0)]
    truth += [{"id": 4, "location": "floor", "position": [0.3, 0.3, -0.05]}]
    truth += [{"id": i, "location": "crate", "position": [0.5, 0.0, 0.05]} for i in range(5, 15)]
    attempts = [attempt(t0, cells[i], 0) for i in range(4)]
    assert op.on_state("go_to_view", truth, attempts) is None
    assert op.on_state("wait_tray", truth, attempts, "state_001.json") == SWAP
    done = [e for e in journal.read() if e["event"] == "tray_done"][-1]
    assert (done["snapshot"], done["attempts"]) == ("state_001.json", 4)  # the full tray's restart point
    op.swapped()
    check = op.checks[0]
    assert sorted(check.in_cells) == [0, 1, 2] and check.errors_mm[0] == pytest.approx(3.0, abs=1e-6)
    assert check.out_of_cell == [3] and check.empty_filled == [cells[3]]
    # The crate runs empty: a refill of 15, then tray 1 (its own pose) takes two of them.
    assert op.on_state("wait_fruit", truth[5:], attempts) == REFILL
    op.refilled(range(1000, 1015))
    t1 = true_tray(*SCENE, 1)
    assert 1e3 * np.linalg.norm(t1.center_xy - t0.center_xy) > 0.1 or abs(t1.yaw - t0.yaw) > 1e-4
    truth1 = [fruit_at(t1, 1000, cells[0], dx_mm=-2.0), fruit_at(t1, 1001, cells[1], dx_mm=4.0)]
    truth1 += [{"id": 4, "location": "floor", "position": [0.3, 0.3, -0.05]}]  # still on the floor
    truth1 += [
        {"id": i, "location": "crate", "position": [0.5, 0.0, 0.05]} for i in [*range(5, 15), *range(1002, 1015)]
    ]
    attempts1 = attempts + [attempt(t1, cells[0], 1), attempt(t1, cells[1], 1)]
    assert op.on_state("wait_tray", truth1, attempts1) == STOP
    op.finish([f for f in truth1 if f["location"] != "tray"])

    ledger = journal.ledger()
    assert ledger.counts() == {"fruit_in": 30, "tray": 6, "reject": 0, "crate": 23, "elsewhere": 1}
    assert ledger.balanced()
    s = shift_summary(ledger, op.checks, trays_completed=2, sim_time_s=600.0)
    assert (s["in_cells"], s["out_of_cell"]) == (5, 1)
    assert s["out_of_cell_share"] == pytest.approx(1 / 6)
    assert s["placement_error_mm"] == pytest.approx(3.0)  # errors 3, 3, 3, 2, 4
    assert s["placed_per_hour"] == pytest.approx(30.0)

    # A new operator on the same journal (a resumed shift) stands where this one ended.
    again = ShiftOperator(journal, *SCENE, trays=2)
    assert again.tray == 2 and again.batch == 1 and len(again.checks) == 2 and again.done
    assert again.checks[0].errors_mm == pytest.approx(check.errors_mm, abs=0.01)  # journalled to 0.01 mm


def test_a_shift_of_no_trays_is_refused(tmp_path):
    with pytest.raises(ValueError, match="at least one tray"):
        ShiftOperator(ShiftJournal(tmp_path / "s.jsonl"), *SCENE, trays=0)


def test_a_graded_shift_counts_rejects_set_aside_and_sound_fruit_best_side_up(tmp_path):
    from fruitpack.experiments.accounting import grading_figures

    journal = ShiftJournal(tmp_path / "shift.jsonl")
    op = ShiftOperator(journal, *SCENE, trays=1)
    op.start(range(15))
    t0 = true_tray(*SCENE, 0)
    cells = t0.fruit_cells()

    def graded(f, grade, defective=False, up=True):
        return dict(f, grade=grade, defective=defective, best_side_up=up)

    # On the tray: 3 sound without a defect, 2 sound with one (one best side up, one not), and a
    # reject the inspection missed. In the bin: 2 true rejects and 1 sound fruit set aside.
    tray = [graded(fruit_at(t0, i, cells[i]), "extra_fancy") for i in range(3)]
    tray += [
        graded(fruit_at(t0, 3, cells[3]), "fancy", True, True),
        graded(fruit_at(t0, 4, cells[4]), "utility", True, False),
    ]
    tray += [graded(fruit_at(t0, 5, cells[5]), "reject", True, False)]
    bin_ = [{"id": i, "location": "reject", "position": [0.45, 0.56, 0.05]} for i in (6, 7, 8)]
    bin_ = [graded(bin_[0], "reject", True), graded(bin_[1], "reject", True), graded(bin_[2], "extra_fancy")]
    crate = [graded({"id": i, "location": "crate", "position": [0.5, -0.2, 0.05]}, "extra_fancy") for i in range(9, 15)]
    attempts = [attempt(t0, cells[i], 0) for i in range(6)]
    assert op.on_state("wait_tray", tray + bin_ + crate, attempts) == STOP
    op.finish(bin_ + crate)

    state, ledger = journal.state(), journal.ledger()
    assert ledger.counts() == {"fruit_in": 15, "tray": 6, "reject": 3, "crate": 6, "elsewhere": 0}
    marks = {int(k): v for e in state.events for k, v in e.get("graded", {}).items()}
    g = grading_figures(ledger.place, marks, "reject")
    assert (g["sorted"], g["true_rejects"], g["rejects_in_tray"]) == (9, 3, 1)
    assert g["defect_recall"] == pytest.approx(2 / 3) and g["defect_precision"] == pytest.approx(2 / 3)
    assert g["best_side_up_share"] == pytest.approx(4 / 5)  # of the 5 sound on the tray
    assert g["best_side_up_share_with_defect"] == pytest.approx(1 / 2) and g["sound_with_defect_on_trays"] == 2
    lo, hi = g["best_side_up_share_ci95"]
    assert lo < 0.8 < hi
    # the crate's fruit were never sorted: they count in none of these
    assert grading_figures({9: "crate"}, {9: ["reject", True, False]}, "reject")["defect_recall"] is None
