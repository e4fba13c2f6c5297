"""One attempt of the picking loop, from an executable grasp plan to the return: execute,
close, check, (grading: inspect; a reject to the reject area), plan the dispose into a free cell
(the first of a few that plans), carry, check, open, return; recorded as an `Attempt`. A mixin
of PickingLoop, on its `cell`, `steps` and `_step`."""

from __future__ import annotations

import time
from collections.abc import Sequence

from fruitpack.loop.cell import Grasp, Inspection
from fruitpack.loop.cycle import Cycle
from fruitpack.loop.errors import SlipInCarry, StepFailed
from fruitpack.loop.records import Attempt, rounded_seconds
from fruitpack.loop.steps import State

DISPOSE_CELLS_TRIED = 3  # free cells planned for, in order, before a held fruit is given up


class AttemptSteps:
    def _plan_dispose(self, free: Sequence[int], inspection: Inspection | None = None):
        """The dispose into the first free cell the planner can reach (a transfer that would carry
        the fruit through a crate wall towards one cell may clear it towards the next); a graded
        fruit's best side is turned up there."""
        first = None
        # (a fruit without a defect found has every side as good: no side to turn up)
        extra = () if inspection is None or not inspection.defects else (inspection.best_side,)
        for cell in free[:DISPOSE_CELLS_TRIED]:
            try:
                return self._step(State.PLAN_DISPOSE, self.cell.plan_dispose, cell, *extra), cell
            except StepFailed as e:
                first = first or e
        raise first

    def _inspect(self, grasp: Grasp) -> tuple[Inspection | None, str]:
        """The held fruit graded (loop.grading): (the inspection, "") or (None, why it could not
        be graded). A fruit not graded is set aside with the rejects: none goes into the tray
        unseen."""
        try:
            return self._step(State.INSPECT, self.cell.inspect, grasp), ""
        except SlipInCarry:
            raise
        except StepFailed as e:
            return None, f"not graded ({e})"

    def _put_back(self) -> str:
        """After an inspection, a fruit still held that went nowhere is carried back over the
        crate before the fingers open: what happened, for the attempt's reason."""
        try:
            if not self.cell.still_held():
                return ""
            self._step(State.EXECUTE_DISPOSE, self.cell.put_back)
        except NotImplementedError:
            return ""
        except StepFailed as e:
            return f"; not carried back over the crate ({e})"
        return "; carried back over the crate"

    def _set_aside(self, why: str) -> tuple[bool, bool, str]:
        """The held fruit carried to the reject area and let go there (by the open step that
        follows): (rejected, dropped, reason)."""
        plan = self._step(State.PLAN_REJECT, self.cell.plan_reject)
        self._step(State.EXECUTE_DISPOSE, self.cell.execute, plan)
        if self._step(State.CHECK_HELD, self.cell.still_held):
            return True, False, f"rejected: {why}"
        return False, True, f"dropped on the way to the reject area ({why})"

    def _attempt(self, cycle: Cycle, view: str, grasp: Grasp, tried: int, plan, free, views_used: int) -> Attempt:
        c = self.cell
        cell = None  # the one planned for, once a dispose is planned
        cell_tried = None  # the cell of a dispose that set off and has not ended
        held = placed = dropped = closed = rejected = False
        width, reason, approach_error = 0.0, "", 0.0
        inspection, away = None, False
        try:
            self._step(State.EXECUTE_GRASP, c.execute, plan)
            approach_error = float(getattr(c, "approach_error_mm", 0.0))
            width = float(self._step(State.CLOSE, c.close_gripper))
            closed = True
            held = bool(self._step(State.CHECK_HELD, c.is_held, width))
            not_graded = ""
            if held and self.rules.grading:
                away = True  # from here the arm may be anywhere between crate and station
                inspection, not_graded = self._inspect(grasp)
            if not held:
                reason = "nothing held after closing"
            elif not_graded or (inspection is not None and inspection.reject):
                why = not_graded or f"graded {inspection.grade}"
                rejected, dropped, reason = self._set_aside(why)
            else:
                dispose, cell = self._plan_dispose(free, inspection)
                cell_tried = cell
                self._step(State.EXECUTE_DISPOSE, c.execute, dispose)
                cell_tried = None  # the dispose ran to its end: the check tells placed from dropped
                if self._step(State.CHECK_HELD, c.still_held):
                    placed, reason = True, "placed"
                else:
                    dropped, reason = True, "dropped during disposal"
        except SlipInCarry as e:  # the arm stopped where the slip was caught
            reason, dropped = str(e), not e.held
            if e.held:  # carried back to the crate: the cell never got it
                cell_tried = None
        except StepFailed as e:
            reason = str(e)
            if away and cell_tried is None:  # nothing set off for a cell: the fruit is still held
                reason += self._put_back()
        for state, fn in ((State.OPEN, c.open_gripper), (State.RETURN, c.return_home)):
            try:
                self._step(state, fn)
            except StepFailed as e:
                reason += f"; {e}"
        calls, reached = cycle.take_calls()
        record = self.steps.record
        return Attempt(
            cycle.index,
            view,
            grasp.target,
            float(grasp.score),
            tried,
            held,
            placed,
            dropped,
            cell if placed else None,
            reason,
            width,
            views_used,
            c.sim_time() - cycle.sim0,
            time.time() - cycle.t0,
            cycle.t0,
            approach_error_mm=approach_error,
            closed=closed,
            planner_calls=calls,
            planner_reached=reached,
            dependency_wait_s=record.waited_s,
            dependency_waits=list(record.waits),
            state_wall_s=rounded_seconds(record.wall_s),
            state_sim_s=rounded_seconds(record.sim_s),
            cell_tried=cell_tried,
            contact_stops=list(c.take_contact_stops()),
            grasp_position=None if grasp.position is None else [float(v) for v in grasp.position],
            nbv=cycle.take_nbv(),
            inspection=None if inspection is None else inspection.record(),
            rejected=rejected,
            release_tilt_deg=round(float(getattr(c, "release_tilt_deg", 0.0)), 2) if placed else 0.0,
        )
