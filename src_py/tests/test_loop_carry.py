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
