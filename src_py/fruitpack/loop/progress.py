"""Where a run of the picking loop stands: fruit placed (in all and on the current tray), the
tray of a shift, the cells taken, failed approach spots and failures in a row; rebuilt from
attempts.jsonl when a run resumes, updated by each attempt."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from fruitpack.loop.records import Attempt


@dataclass
class Progress:
    index: int = 0  # the next attempt's
    placed: int = 0
    tray: int = 0  # the shift's current tray (0: the first)
    trays: set[int] = field(default_factory=lambda: {0})
    placed_on_tray: int = 0
    used_cells: set = field(default_factory=set)  # the current tray's cells placed into or tried
    failed_spots: list[np.ndarray] = field(default_factory=list)  # grasp positions of approaches that failed
    failures_in_a_row: int = 0  # attempts (the gripper closed) in a row that placed nothing
    reopened: set = field(default_factory=set)  # the current tray's cells a tray check found emptied
    placed_cells: set = field(default_factory=set)  # the current tray's cells placed into (and not emptied since)
    # the current tray's cells of disposes that set off and did not end: a fruit may have
    # fallen into one, so none is planned for again until a tray check sees it empty
    tried_cells: set = field(default_factory=set)

    @staticmethod
    def resumed(previous: Sequence[dict], tray: int | None = None) -> Progress:
        """From attempts.jsonl's lines: a resumed run goes on with its last tray, so only that
        tray's cells are taken; `tray`: a shift restarted at that tray's start, begun empty
        (attempts.jsonl was cut there, so none of its attempts may be left)."""
        last = max((int(a.get("tray", 0)) for a in previous), default=0)
        if tray is not None and previous and tray <= last:
            raise ValueError(
                f"a shift restarted at tray {tray} has attempts of tray {last} left: cut attempts.jsonl first"
            )
        tray = last if tray is None else tray
        on_tray = [a for a in previous if int(a.get("tray", 0)) == tray]
        p = Progress(
            index=len(previous),
            placed=sum(a["placed"] for a in previous),
            tray=tray,
            trays={int(a.get("tray", 0)) for a in previous} | {tray},
            placed_on_tray=sum(a["placed"] for a in on_tray),
            placed_cells={a["cell"] for a in on_tray if a["placed"]},
            used_cells={a["cell"] for a in on_tray if a["placed"]}
            | {a["cell_tried"] for a in on_tray if a.get("cell_tried") is not None},
            tried_cells={a["cell_tried"] for a in on_tray if a.get("cell_tried") is not None},
            failed_spots=[
                np.asarray(a["grasp_position"], float)
                for a in previous
                if not a.get("closed", True) and a.get("grasp_position") is not None
            ],
        )
        for a in previous:
            if a.get("closed", True):
                p.failures_in_a_row = 0 if a["placed"] or a.get("rejected") else p.failures_in_a_row + 1
        return p

    def new_tray(self) -> None:
        self.tray += 1
        self.trays.add(self.tray)
        self.used_cells, self.placed_on_tray, self.reopened, self.placed_cells = set(), 0, set(), set()
        self.tried_cells = set()

    def add(self, attempt: Attempt) -> None:
        self.index += 1
        if attempt.closed:  # a blocked approach is not an attempt (SPEC)
            # a fruit set aside as a reject was handled as it should be: no failure
            self.failures_in_a_row = 0 if attempt.placed or attempt.rejected else self.failures_in_a_row + 1
        if attempt.placed:
            self.placed += 1
            self.placed_on_tray += 1
            self.used_cells.add(attempt.cell)
            self.placed_cells.add(attempt.cell)
        if attempt.cell_tried is not None:
            self.used_cells.add(attempt.cell_tried)
            self.tried_cells.add(attempt.cell_tried)
        if not attempt.closed and attempt.grasp_position is not None:
            self.failed_spots.append(np.asarray(attempt.grasp_position, float))

    def checked_cells(self) -> set:
        """The cells a tray check looks at: those placed into and those tried."""
        return self.placed_cells | self.tried_cells

    def tray_checked(self, emptied: set, taken: set) -> set:
        """A tray check's findings (cell.check_tray on checked_cells): a cell placed into that
        shows no fruit is free again once a tray (its placement no longer counts towards the
        tray's), as is one full at the tray's first look that shows none now; a tried cell that
        shows none never got its fruit and is free again; a tried cell with a fruit in it, or a
        cell a fruit rolled into, is taken. The cells freed."""
        emptied = set(emptied)
        reopen = (emptied & self.placed_cells) - self.reopened
        never_got = emptied & self.tried_cells
        # A cell full at the tray's first look that shows no fruit now (its fruit rolled or
        # was taken out): the cell's grid offers it again, once a tray; no placement of ours
        # is undone.
        prefilled = emptied - self.placed_cells - self.tried_cells - self.reopened
        self.reopened |= reopen | prefilled
        self.tried_cells -= never_got
        freed = reopen | never_got | prefilled
        self.used_cells = (self.used_cells - freed) | set(taken)
        self.placed_cells -= reopen
        self.placed_on_tray = max(0, self.placed_on_tray - len(reopen))
        return freed
