"""The picking loop in a shift (loop.continuous) against a scripted cell: a full tray waits for a
new one and fills it, an empty crate waits for a refill, each attempt names its tray, a resumed
shift goes on with its last tray, and a stop ends a wait."""

import json
import threading
import time

import pytest
from test_picking_loop import ScriptedCell, make_loop

from fruitpack.loop.steps import State


class ShiftCell(ScriptedCell):
    """A scripted cell with a tray of `cells` cells swapped after `swap_after` looks at a full
    tray, and the crate refilled with `refill` fruit after `refill_after` looks at an empty one."""

    def __init__(self, fruit, cells, swap_after=2, refill=(), refill_after=2, **kw):
        super().__init__(fruit=fruit, cells=cells, **kw)
        self.cells, self.swap_after, self.refill_after = cells, swap_after, refill_after
        self.refills = list(refill)
        self.tray_looks = self.fruit_looks = 0
        self.trays = 1
        self.next_id = 100

    def new_tray_seen(self):
        self.t += 2.0  # the poll period on the robot's clock
        self.tray_looks += 1
        if self.tray_looks % self.swap_after:
            return False
        self.free = list(range(self.cells))
        self.trays += 1
        return True

    def fruit_seen(self):
        self.t += 2.0
        self.fruit_looks += 1
        if self.refills and self.fruit_looks % self.refill_after == 0:
            n = self.refills.pop(0)
            self.fruit += list(range(self.next_id, self.next_id + n))
            self.next_id += n
        return len(self.fruit)


def run_in_thread(loop, stop_when, timeout=20.0):
    """The loop on a thread, stopped once stop_when() holds."""
    out = {}
    th = threading.Thread(target=lambda: out.setdefault("result", loop.run()))
    th.start()
    t_end = time.time() + timeout
    while time.time() < t_end and th.is_alive() and not stop_when():
        time.sleep(0.01)
    loop.stop()
    th.join(timeout)
    assert not th.is_alive(), "the loop did not end after stop()"
    return out["result"]


def test_a_full_tray_waits_for_a_new_one_and_the_shift_fills_it(tmp_path):
    states = []
    cell = ShiftCell(fruit=7, cells=3)
    loop = make_loop(cell, tmp_path / "attempts.jsonl", continuous=True, on_state=lambda s, n: states.append((s, n)))
    result = run_in_thread(loop, lambda: cell.trays == 3 and not cell.fruit)
    lines = [json.loads(x) for x in (tmp_path / "attempts.jsonl").read_text().splitlines()]
    # 3 + 3 + 1 fruit over three trays; cells counted per tray
    assert [(a["tray"], a["cell"]) for a in lines] == [(0, 0), (0, 1), (0, 2), (1, 0), (1, 1), (1, 2), (2, 0)]
    assert result.placed == 7 and result.trays == 3
    assert cell.tray_looks == 4  # two looks a swap, two swaps
    notes = [n for s, n in states if s is State.WAIT_TRAY]
    assert "the tray is full: waiting for a new one" in notes and "a new tray: its grid next" in notes


def test_an_empty_crate_waits_for_a_refill_then_picks_it(tmp_path):
    cell = ShiftCell(fruit=2, cells=18, refill=[3], refill_after=3)
    loop = make_loop(cell, tmp_path / "attempts.jsonl", continuous=True)
    result = run_in_thread(loop, lambda: cell.fruit_looks >= 4 and not cell.fruit)
    assert result.placed == 5 and result.stop_reason == "stopped"  # stopped while it waited
    assert [a.target for a in result.attempts] == [0, 1, 100, 101, 102]
    # The first wait: three looks (0, 0, then 3 fruit); the second never sees more than 0.
    assert cell.fruit_looks >= 4 and cell.trays == 1


def test_max_placed_is_a_trays_in_a_shift():
    cell = ShiftCell(fruit=6, cells=5, swap_after=1)
    loop = make_loop(cell, continuous=True, max_placed=2)
    result = run_in_thread(loop, lambda: not cell.fruit)
    assert [a.tray for a in result.attempts] == [0, 0, 1, 1, 2, 2]
    assert [a.cell for a in result.attempts] == [0, 1, 0, 1, 0, 1]


def test_a_resumed_shift_goes_on_with_its_last_tray(tmp_path):
    path = tmp_path / "attempts.jsonl"
    cell = ShiftCell(fruit=4, cells=3, swap_after=1)
    run_in_thread(make_loop(cell, path, continuous=True), lambda: cell.trays == 2 and len(cell.fruit) == 0)
    first = [json.loads(x) for x in path.read_text().splitlines()]
    assert [(a["tray"], a["cell"]) for a in first] == [(0, 0), (0, 1), (0, 2), (1, 0)]
    # The shift killed and resumed: tray 1 has cell 0 taken, two more fruit come.
    cell2 = ShiftCell(fruit=2, cells=3, swap_after=1)
    cell2.free = [1, 2]
    result = run_in_thread(make_loop(cell2, path, continuous=True), lambda: not cell2.fruit)
    assert [(a.tray, a.cell, a.index) for a in result.attempts] == [(1, 1, 4), (1, 2, 5)]


def test_without_continuous_a_full_tray_ends_the_loop_and_a_cell_that_cannot_wait_ends_it_too():
    cell = ShiftCell(fruit=5, cells=2)
    result = make_loop(cell).run()
    assert result.stop_reason == "the tray grid is full" and result.placed == 2 and cell.tray_looks == 0
    plain = ScriptedCell(fruit=5, cells=2)  # no new_tray_seen: NotImplementedError
    result = make_loop(plain, continuous=True).run()
    assert result.stop_reason == "the tray grid is full" and result.placed == 2


def test_a_shift_restarted_at_a_trays_start_begins_that_tray_empty(tmp_path):
    """The resume of `fruitpack shift`: attempts.jsonl cut where tray 1 started, the loop told
    to start on tray 1; its cells are all free, its attempts number on from the cut."""
    path = tmp_path / "attempts.jsonl"
    cell = ShiftCell(fruit=5, cells=3, swap_after=1)
    run_in_thread(make_loop(cell, path, continuous=True), lambda: cell.trays == 2 and len(cell.fruit) == 0)
    lines = path.read_text().splitlines()
    path.write_text("".join(x + "\n" for x in lines[:3]))  # tray 1's two attempts cut
    cell2 = ShiftCell(fruit=2, cells=3, swap_after=1)
    result = run_in_thread(make_loop(cell2, path, continuous=True, start_tray=1), lambda: not cell2.fruit)
    assert [(a.tray, a.cell, a.index) for a in result.attempts] == [(1, 0, 3), (1, 1, 4)]
    # a start before the attempts' last tray would count that tray's fruit twice
    loop = make_loop(ShiftCell(fruit=1, cells=3), path, continuous=True, start_tray=0)
    with pytest.raises(ValueError, match="cut attempts.jsonl first"):
        loop.run()


def test_a_refill_seen_has_the_crate_measured_again_before_picking(tmp_path):
    states = []

    class MeasuringCell(ShiftCell):
        measured = 0

        def crate_refilled(self):
            self.measured += 1
            return "the crate measured +20.0 mm, +0.0 mm, +1.00 deg from where it was: taken"

    cell = MeasuringCell(fruit=1, cells=18, refill=[2], refill_after=2)
    loop = make_loop(cell, tmp_path / "attempts.jsonl", continuous=True, on_state=lambda s, n: states.append((s, n)))
    result = run_in_thread(loop, lambda: cell.fruit_looks >= 3 and not cell.fruit)
    assert result.placed == 3 and cell.measured == 2  # at the shift's start, after the refill
    notes = [(s, n) for s, n in states if s in (State.WAIT_FRUIT, State.MEASURE_CRATE) and n]
    found = (State.MEASURE_CRATE, "the crate measured +20.0 mm, +0.0 mm, +1.00 deg from where it was: taken")
    assert notes[0] == found  # the shift's start
    refilled = notes.index((State.WAIT_FRUIT, "2 fruit seen in the crate (were 0): picking again"))
    assert notes[refilled + 1] == found  # measured before the first pick from the refill
