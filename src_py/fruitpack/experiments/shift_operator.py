"""The packer of a simulated shift (issue 32), ROS-free: watches the loop's state and the sim's
truth, takes a full tray away (checked against the cells the loop filled) and sets down the
next, refills an empty crate, and writes every event to the shift's journal before acting on it.
A ROS node (or a test) feeds it and performs the actions it returns on the sim."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence

import numpy as np

from fruitpack.experiments.accounting import TrayCheck, check_tray, grading_marks
from fruitpack.experiments.shift_journal import ShiftJournal
from fruitpack.sim.continuation import swap_offset
from fruitpack.sim.realism import cell_for
from fruitpack.workcell import Tray, tray

SWAP, REFILL, STOP = "swap", "refill", "stop"


def true_tray(fruit: str, count: int, seed: int, realism: str, tray_index: int) -> Tray:
    """Where tray `tray_index` of the shift lies in the sim: the scene's own draw for the first,
    swap_offset's for the others (nominal: workcell.yaml's pose for every tray)."""
    cell = cell_for(realism, fruit, count, seed)
    if cell is None:
        return tray()
    if tray_index > 0:
        cell = dataclasses.replace(cell, tray_offset=swap_offset(fruit, count, seed, tray_index))
    return cell.true_tray()


class ShiftOperator:
    def __init__(
        self,
        journal: ShiftJournal,
        fruit: str,
        count: int,
        seed: int,
        realism: str,
        trays: int,
        clock: Callable[[], float] | None = None,
    ):
        """trays: how many trays the shift fills; after the last the operator says stop. clock:
        the robot's (sim) time, written as `t` with every event (the shift's duration)."""
        if trays < 1:
            raise ValueError(f"a shift fills at least one tray, not {trays}")
        self.journal, self.trays, self.clock = journal, trays, clock
        self.scene = (fruit, count, seed, realism)
        state = journal.state()
        self.tray = state.next_tray
        self.batch = max((e.get("batch", 0) for e in state.events if e["event"] == "batch"), default=-1)
        self.checks = [TrayCheck.from_json(d["check"]) for d in state.trays_done if "check" in d]
        self._gone: set[int] = {f for d in state.trays_done for f in d.get("placed", []) + d.get("elsewhere", [])}

    def start(self, fruit_ids: Sequence[int], snapshot: str | None = None, attempts: int = 0) -> None:
        """The shift's first fill and tray (a resumed shift starts its tray again instead)."""
        if self.batch < 0:
            self._write("batch", batch=0, fruit_ids=list(fruit_ids), seed=self.scene[2])
            self.batch = 0
        self._write("tray_start", tray=self.tray, snapshot=snapshot, attempts=attempts)

    @property
    def done(self) -> bool:
        """Every tray of the shift filled (a shift resumed after its last tray only finishes)."""
        return self.tray >= self.trays

    def on_state(
        self, state: str, truth: Sequence[dict], attempts: Sequence[dict], snapshot: str | None = None
    ) -> str | None:
        """The loop's state with this moment's truth (id, location, position of every fruit in the
        scene), attempts.jsonl's lines and (waiting for a tray) the sim's restart point: the
        action to take, journalled first."""
        if state == "wait_tray":
            return self._tray_done(truth, attempts, snapshot)
        if state == "wait_fruit":
            return REFILL
        return None

    def refilled(self, fruit_ids: Sequence[int]) -> None:
        """The sim's answer to a refill: the batch's fruit are in the crate."""
        self.batch += 1
        self._write("batch", batch=self.batch, fruit_ids=list(fruit_ids), seed=self.scene[2] + self.batch)

    def swapped(self, snapshot: str | None = None, attempts: int = 0) -> None:
        """The next tray is in place."""
        self._write("tray_start", tray=self.tray, snapshot=snapshot, attempts=attempts)

    def finish(self, truth: Sequence[dict]) -> None:
        """The shift's end: where everything still in the scene lies."""
        left = [f for f in truth if f["id"] not in self._gone]
        self._write("shift_done", locations={str(f["id"]): f["location"] for f in left}, graded=grading_marks(left))

    def _write(self, event: str, **fields) -> None:
        if self.clock is not None:
            fields["t"] = round(float(self.clock()), 3)
        self.journal.write(event, **fields)

    def _tray_done(self, truth: Sequence[dict], attempts: Sequence[dict], snapshot: str | None) -> str:
        t = true_tray(*self.scene, self.tray)
        filled = [_cell_rc(t, a["cell"]) for a in attempts if a.get("tray", 0) == self.tray and a["placed"]]
        on_tray = {f["id"]: np.asarray(f["position"], float) for f in truth if f["location"] == "tray"}
        check = check_tray(t, on_tray, filled)
        # Off the table or on the floor: picked up by the packer with the tray, out of the count.
        elsewhere = [
            f["id"] for f in truth if f["location"] in ("table", "floor", "other") and f["id"] not in self._gone
        ]
        self._write(
            "tray_done",
            tray=self.tray,
            placed=sorted(on_tray),
            elsewhere=elsewhere,
            check=check.to_json(),
            graded=grading_marks([f for f in truth if f["id"] in on_tray]),
            snapshot=snapshot,
            attempts=len(attempts),
        )
        self._gone |= set(on_tray) | set(elsewhere)
        self.checks.append(check)
        self.tray += 1
        return STOP if self.tray >= self.trays else SWAP


def _cell_rc(t: Tray, cell: int) -> tuple[int, int]:
    """The loop's cell id (row * cols + col) as (row, col)."""
    return divmod(int(cell), t.cols)
