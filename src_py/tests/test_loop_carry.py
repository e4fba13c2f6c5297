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


class TrayTruthCell(SlippingCell):
    """Disposes that slip (the fruit falls back into the crate), and a tray check that reports
    the tray as it is: the cells holding a fruit the loop placed."""

    def __init__(self, slips, **kw):
        super().__init__(slips, **kw)
        self.in_cells, self.checks = set(), []

    def execute(self, plan):
        super().execute(plan)
        if plan[0] == "dispose":
            self.in_cells.add(plan[1])

    def check_tray(self, cells):
        self.checks.append(set(cells))
        emptied = set(cells) - self.in_cells
        self.free = sorted(set(self.free) | emptied)  # the grid as seen: what shows no fruit is free
        return emptied, self.in_cells - set(cells)


def test_cells_of_disposes_that_failed_are_freed_by_the_tray_check(tmp_path):
    # The benchmark shift's tray 3 (issue 32): 13 disposes that slipped or hit a reflex each left
    # their cell marked tried, and the tray was called full with 5 fruit in 18 cells. The check
    # now looks at the tried cells too and frees those that show no fruit.
    slips = {i: True for i in range(0, 8, 2)}  # attempts 0, 2, 4, 6: carried back, cell tried
    slips.update({i: False for i in (1, 3)})  # attempts 1, 3: the fruit fell
    for held in (True, False):
        cell = TrayTruthCell({k: v for k, v in slips.items() if v == held}, fruit=12, cells=4)
        result = make_loop(cell, tmp_path / f"attempts_{held}.jsonl", check_full_tray=True).run()
        assert result.stop_reason == "the tray grid is full"
        assert sorted(a.cell for a in result.attempts if a.placed) == [0, 1, 2, 3], held  # every cell filled
        assert cell.in_cells == {0, 1, 2, 3}
    # Without the check the tried cells stay taken: the tray ends part empty.
    plain = TrayTruthCell({0: False, 1: False}, fruit=12, cells=4)
    result = make_loop(plain, tmp_path / "plain.jsonl", check_full_tray=False).run()
    assert result.placed == 2 and plain.checks == []


def test_a_resumed_tray_remembers_its_tried_cells():
    from fruitpack.loop.progress import Progress

    lines = [
        {"placed": True, "cell": 0, "tray": 1},
        {"placed": False, "cell": None, "cell_tried": 1, "tray": 1, "closed": True},
        {"placed": False, "cell": None, "cell_tried": 4, "tray": 0, "closed": True},
    ]
    p = Progress.resumed(lines)
    assert p.tried_cells == {1} and p.used_cells == {0, 1} and p.checked_cells() == {0, 1}
    assert p.tray_checked({1}, set()) == {1} and p.used_cells == {0} and not p.tried_cells


def test_a_cell_full_at_the_first_look_that_empties_is_offered_again_once():
    from fruitpack.loop.progress import Progress

    p = Progress(placed_cells={0}, used_cells={0}, placed_on_tray=1)
    # cell 5 held a fruit when the tray was first seen (not ours) and shows none now
    assert p.tray_checked({5}, set()) == {5} and p.placed_on_tray == 1  # no placement of ours undone
    assert p.tray_checked({5}, set()) == set()  # once a tray
