"""A slip in the carry through the loop (a scripted cell whose dispose raises SlipInCarry): a fruit
carried back over the crate is no drop and is picked again, one that fell is a drop; both
attempts are recorded with the slip's reason, and the tray gets only what reached it."""

import json

from test_picking_loop import ScriptedCell, make_loop

from fruitpack.loop.errors import SlipInCarry


class SlippingCell(ScriptedCell):
    def __init__(self, slips, **kw):
        super().__init__(**kw)
        self.slips = dict(slips)  # attempt index -> the fruit still held when the slip was caught

    def execute(self, plan):
        super().execute(plan)
        if plan[0] == "dispose" and self.attempt in self.slips:
            held = self.slips.pop(self.attempt)
            if not held:
                self.fruit.remove(self.holding)  # it fell (out of the crate)
            raise SlipInCarry(f"slipped in the carry (the fingers closed): {'put back' if held else 'fell'}", held)


def test_a_slip_put_back_is_picked_again_and_one_that_fell_is_a_drop(tmp_path):
    path = tmp_path / "attempts.jsonl"
    cell = SlippingCell({0: True, 2: False}, fruit=3, cells=5)
    result = make_loop(cell, path).run()
    lines = [json.loads(x) for x in path.read_text().splitlines()]
    assert [(a["placed"], a["dropped"]) for a in lines] == [(False, False), (True, False), (False, True), (True, False)]
    assert "slipped in the carry" in lines[0]["reason"] and "put back" in lines[0]["reason"]
    assert lines[0]["cell"] is None and lines[0]["cell_tried"] is None  # the cell stays free for the next
    assert lines[2]["cell_tried"] == 1  # a fruit that fell may lie in the cell it was going to
    assert result.placed == 2 and lines[1]["cell"] == 0
    assert [a["target"] for a in lines] == [0, 0, 1, 2]  # the fruit put back is the next one picked


class CheckedCell(ScriptedCell):
    """A scripted cell whose tray check finds the fruit of `gone` cells rolled out (once)."""

    def __init__(self, gone, **kw):
        super().__init__(**kw)
        self.gone, self.checks = set(gone), []

    def check_tray(self, placed):
        self.checks.append(set(placed))
        emptied, self.gone = self.gone & set(placed), set()
        self.free = sorted(set(self.free) | emptied)
        return emptied, set()


def test_a_full_tray_checked_again_fills_the_cell_whose_fruit_rolled_out_then_ends(tmp_path):
    cell = CheckedCell({1}, fruit=6, cells=3)
    result = make_loop(cell, tmp_path / "attempts.jsonl", check_full_tray=True).run()
    assert [a.cell for a in result.attempts] == [0, 1, 2, 1]  # cell 1 filled again
    assert cell.checks == [{0, 1, 2}, {0, 1, 2}]  # a second check finds nothing new: full
    assert result.stop_reason == "the tray grid is full" and result.placed == 4
    # without the check the loop ends at the first full tray
    plain = CheckedCell({1}, fruit=6, cells=3)
    result = make_loop(plain, check_full_tray=False).run()
    assert [a.cell for a in result.attempts] == [0, 1, 2] and plain.checks == []


def test_in_a_shift_a_reopened_cell_counts_against_the_trays_max_placed():
    from test_loop_shift import ShiftCell, run_in_thread

    class CheckedShiftCell(ShiftCell):
        def __init__(self, **kw):
            super().__init__(**kw)
            self.gone = {0}

        def check_tray(self, placed):
            emptied, self.gone = self.gone & set(placed), set()
            self.free = sorted(set(self.free) | emptied)
            return emptied, set()

    cell = CheckedShiftCell(fruit=5, cells=5, swap_after=1)
    loop = make_loop(cell, continuous=True, max_placed=2, check_full_tray=True)
    result = run_in_thread(loop, lambda: not cell.fruit)
    assert [(a.tray, a.cell) for a in result.attempts][:4] == [(0, 0), (0, 1), (0, 0), (1, 0)]
