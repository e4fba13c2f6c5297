"""The picking loop (thesis 3.7, figure 3.11), ROS-free.

view -> capture -> segment -> grid -> choose target -> grasps (none: the next best view, then
the predefined views) -> plan grasp (infeasible: the next candidate) -> execute -> close ->
held? -> plan dispose into the next free cell -> execute -> open -> return, until the grid is
full, `max_placed` fruit are placed, or no view gives a graspable fruit (after nudges).

Everything the loop does to the world goes through a `PickingCell` (fruitpack.loop.cell), each
call a step (fruitpack.loop.steps) under its state's timeout and retry limit. Every attempt is
appended to attempts.jsonl as it ends (fruitpack.loop.records)."""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np

from fruitpack.loop.attempt import AttemptSteps
from fruitpack.loop.cell import Grasp, PickingCell
from fruitpack.loop.cycle import Cycle, Look, LoopRules
from fruitpack.loop.errors import NothingGraspable, ReflexStop, StepFailed
from fruitpack.loop.progress import Progress
from fruitpack.loop.records import Attempt, AttemptLog, LoopResult
from fruitpack.loop.steps import DEFAULT_LIMITS, Backoff, State, StepLimits, StepRunner
from fruitpack.loop.views import ViewQueue
from fruitpack.loop.waits import NOTHING_GRASPABLE, TRAY_FULL, measure_crate, wait_out

log = logging.getLogger(__name__)


class PickingLoop(AttemptSteps):
    def __init__(
        self,
        cell: PickingCell,
        rules: LoopRules,
        attempts_path: Path | None = None,
        limits: dict[State, StepLimits] | None = None,
        backoff: Backoff | None = None,
        dependency_wait_s: float = 600.0,
        on_state: Callable[[State, str], None] | None = None,
        on_attempt: Callable[[Attempt], None] | None = None,
        start_tray: int | None = None,
    ):
        """dependency_wait_s: the longest wait for one dependency to come back before the step fails.
        start_tray: a resumed shift's tray, begun empty (None: go on with attempts.jsonl's last)."""
        self.cell, self.rules = cell, rules
        self.log = AttemptLog(attempts_path)
        self.steps = StepRunner(
            dict(DEFAULT_LIMITS) if limits is None else limits,
            backoff or Backoff(),
            dependency_wait_s,
            cell.sim_time,
            on_state,
        )
        self.on_attempt = on_attempt
        self.start_tray = start_tray
        self._failed_spots: list[np.ndarray] = []  # grasp positions of approaches that failed
        self._cycle: Cycle | None = None
        self._retune_lock = threading.Lock()
        self._pending = None  # settings the operator set, for the next cycle

    def retune(self, settings) -> None:
        """New operator settings (a LoopSettings: its rules and the cell's settings) from the
        next cycle on: a cycle runs on one set of settings from start to end. Any thread."""
        with self._retune_lock:
            self._pending = settings

    def _take_retune(self) -> None:
        with self._retune_lock:
            settings, self._pending = self._pending, None
        if settings is not None:
            self.rules = settings.rules
            self.cell.retune(settings)
            log.info("new settings from this cycle on")

    # ------------------------------------------------------------- control
    def pause(self):
        self.steps.pause()

    def resume(self):
        self.steps.resume()

    def stop(self):
        self.steps.stop()

    def set_step_mode(self, on: bool) -> None:
        """Step mode on: every motion waits for step() (any thread)."""
        self.steps.step_mode = bool(on)

    def step(self) -> None:
        """In step mode: the next motion may run."""
        self.steps.go()

    @property
    def state(self) -> State:
        return self.steps.state

    @property
    def waiting(self) -> str:
        return self.steps.waiting

    def _step(self, state: State, fn: Callable, *args):
        return self.steps.run(state, fn, *args)

    def _enter(self, state: State, note: str = ""):
        self.steps.enter(state, note)

    # ------------------------------------------------------------- the loop
    def run(self) -> LoopResult:
        t_start = time.time()
        attempts: list[Attempt] = []
        p = self.progress = Progress.resumed(self.log.previous(), self.start_tray)
        self._failed_spots = p.failed_spots
        stop_reason = ""
        if self.rules.continuous:  # a shift (or its resume) may start with the crate elsewhere
            measure_crate(self.steps, self.cell)
        while not stop_reason:
            if self.steps.stopped:
                stop_reason = "stopped"
                break
            self._take_retune()
            rules = self.rules
            if rules.continuous and p.placed_on_tray >= rules.max_placed:
                attempt, stop_reason = None, TRAY_FULL  # max_placed is a tray's in a shift
            elif not rules.continuous and p.placed >= rules.max_placed:
                stop_reason = f"{p.placed} fruit placed"
                break
            elif 0 < rules.max_consecutive_failures <= p.failures_in_a_row:
                stop_reason = f"{p.failures_in_a_row} failed attempts in a row"
                break
            else:
                attempt, stop_reason = self._one_cycle(p.index, p.used_cells)
            if attempt is None and stop_reason == TRAY_FULL and rules.check_full_tray and self._tray_reopened(p):
                stop_reason = ""
                continue
            if attempt is None:
                if not (rules.continuous and wait_out(self.steps, self.cell, stop_reason)):
                    stop_reason = "stopped" if self.steps.stopped else stop_reason
                    break
                if stop_reason == TRAY_FULL:
                    p.new_tray()
                p.failures_in_a_row, stop_reason = 0, ""
                continue
            attempt.tray = p.tray
            attempts.append(attempt)
            self.log.append(attempt)
            if self.on_attempt:
                self.on_attempt(attempt)
            p.add(attempt)
        self._enter(State.DONE, stop_reason)
        self.steps.close()
        calls, reached = self._cycle.take_calls() if self._cycle else (0, 0)
        nbv = self._cycle.take_nbv() if self._cycle else []
        return LoopResult(attempts, p.placed, stop_reason, time.time() - t_start, calls, reached, nbv, len(p.trays))

    def _tray_reopened(self, p: Progress) -> bool:
        """The tray seen again before it is called full: True when cells it had filled (each
        once a tray) or tried (a dispose that did not end) show no fruit now and are free
        again; a cell that cannot look, or a look that fails, leaves the tray full as counted."""
        try:
            emptied, taken = self._step(State.CHECK_TRAY, self.cell.check_tray, p.checked_cells())
        except NotImplementedError:
            return False
        except StepFailed as e:
            log.warning("tray check failed (%s): the tray counts as full", e)
            return False
        reopen = p.tray_checked(emptied, taken)
        note = "every cell checked holds a fruit" if not emptied else f"cells {sorted(emptied)} show no fruit"
        if taken:
            note += f"; cells {sorted(taken)} took a fruit that rolled in"
        self._enter(State.CHECK_TRAY, note + (f": filling {sorted(reopen)} again" if reopen else ""))
        return bool(reopen)

    def _one_cycle(self, index: int, used_cells: set) -> tuple[Attempt | None, str]:
        """One attempt, or None and the reason the loop ends."""
        c, rules = self.cell, self.rules
        self.steps.new_record()
        cycle = self._cycle = Cycle(index, time.time(), c.sim_time())
        # While a nudge is left to make, grasps scoring under min_grasp_score wait: a fruit rolled
        # off the wall may give a good one.
        look = self._look(cycle, used_cells, ViewQueue(c.views, rules.max_nudges == 0, rules.max_nbv_views))
        while look.attempt is None and look.reason == NOTHING_GRASPABLE and len(cycle.nudges) < rules.max_nudges:
            failed = self._nudge(cycle)
            if failed is None:
                break  # nothing to nudge
            if failed:
                look.reason += f"; the nudge failed ({failed})"
                break
            cycle.nudge_on = None
            cycle.views_before += look.views.used
            take_weak = len(cycle.nudges) >= rules.max_nudges
            look = self._look(cycle, used_cells, ViewQueue(c.views, take_weak, rules.max_nbv_views))
        if look.attempt is None and look.reason == NOTHING_GRASPABLE and look.views.weak:
            # Nothing (more) to nudge: the best of the weak grasps the views gave.
            cycle.views_before += look.views.used
            best = look.views.best_weak()
            look = self._look(cycle, used_cells, ViewQueue(order=[(best, True)], max_nbv=rules.max_nbv_views))
        if cycle.nudges and look.attempt is None:
            n = len(cycle.nudges)
            look.reason += f" ({n} nudge{'s' if n > 1 else ''} before)"
        if look.attempt is not None:
            look.attempt.nudges = len(cycle.nudges)
        if look.unreachable and c.recovery_view:
            # Plans from an odd pose (an arm left at a far tray cell) can all fail where the
            # same views are reachable from a pose the loop knows.
            self._enter(State.GO_TO_VIEW, f"no view reachable from here: through the {c.recovery_view} view")
            try:
                self._step(State.GO_TO_VIEW, c.go_to_view, c.recovery_view)
            except StepFailed as e:
                return None, f"{look.reason}; nor the {c.recovery_view} view ({e})"
            cycle.views_before = 0  # the views could not be reached: none was used
            look = self._look(cycle, used_cells, ViewQueue(c.views, True, rules.max_nbv_views))
        if look.attempt is not None:
            look.attempt.views_used += cycle.views_before
        return look.attempt, look.reason

    def _nudge(self, cycle: Cycle) -> str | None:
        """A nudge from the cycle's first segmented view: "" once made (its plan appended to
        cycle.nudges), None when there is nothing to nudge, else why its plan or motion failed
        (the loop then ends)."""
        if cycle.nudge_on is None:
            return None
        plan = None
        try:
            plan = self._step(State.PLAN_NUDGE, self.cell.plan_nudge, *cycle.nudge_on, list(cycle.nudges))
            if plan is None:
                self._enter(State.PLAN_NUDGE, "nothing to nudge")
                return None
            self._step(State.NUDGE, self.cell.execute, plan)
        except ReflexStop as e:
            # Stopped pressing on the fruit, the robot recovered: the push went part of its way
            # (the fruit may have moved), so it counts as made and the views are looked at again.
            if plan is None:
                self._enter(State.PLAN_NUDGE, f"nudge failed: {e}")
                return str(e)
            self._enter(State.NUDGE, f"nudge stopped by a collision reflex, recovered: {e}")
            cycle.nudges.append(plan)
            return ""
        except StepFailed as e:
            self._enter(State.NUDGE, f"nudge failed: {e}")
            return str(e)
        cycle.nudges.append(plan)
        return ""

    def _look(self, cycle: Cycle, used_cells: set, views: ViewQueue) -> Look:
        """The views in turn until one gives a feasible grasp plan."""
        c, rules = self.cell, self.rules
        c.begin_look()
        unreachable = 0  # views whose motion failed
        failures = []  # views that could not be looked at or asked (not "nothing graspable")
        for view, accept_weak in views:
            obs = seg = None
            moved = False
            try:
                self._step(State.GO_TO_VIEW, c.go_to_view, view)
                moved = True
                obs = self._step(State.CAPTURE, c.capture)
                # From the frame to the grasp decision on it, per stage (SPEC's frame_to_grasp):
                # the frame's age on the robot's clock when it came, then wall time.
                t_frame = time.time()
                stages = {"frame_age": 1e3 * self._frame_age(obs)}
                seg = self._step(State.SEGMENT, c.segment, obs)
                stages["segment"] = 1e3 * (time.time() - t_frame)
                if cycle.nudge_on is None:
                    cycle.nudge_on = (obs, seg)
                perception_s = time.time() - t_frame
                t_grid = time.time()
                free = [f for f in self._step(State.DETECT_GRID, c.detect_grid, obs) if f not in used_cells]
                stages["detect_grid"] = 1e3 * (time.time() - t_grid)
                if not free:
                    return Look(None, TRAY_FULL, False, views)
                t_grasp = time.time()
                candidates = self._step(State.GENERATE_GRASPS, c.grasps, obs, seg)
                stages["generate_grasps"] = 1e3 * (time.time() - t_grasp)
                perception_s += time.time() - t_grasp
            except StepFailed as e:
                self._enter(State.GO_TO_VIEW, f"view {view}: {e}")
                if not isinstance(e, NothingGraspable):
                    failures.append(f"{view}: {e}")
                    unreachable += int(not moved)
                else:
                    self._next_best_view(obs, seg, views)
                continue
            if candidates and candidates[0].score < rules.min_grasp_score and not accept_weak:
                views.add_weak(candidates[0].score, view)
                self._enter(
                    State.GO_TO_VIEW,
                    f"view {view}: best grasp scores {candidates[0].score:.2f} "
                    f"(< {rules.min_grasp_score:g}): the next view first",
                )
                self._next_best_view(obs, seg, views)
                continue
            t_plan = time.time()
            grasp, tried, plan = self._plan_grasp(cycle, view, candidates)
            if plan is None:
                self._next_best_view(obs, seg, views)
                continue  # nothing feasible from this view: the next one
            stages["plan_grasp"] = 1e3 * (time.time() - t_plan)
            decided_ms = stages["frame_age"] + 1e3 * (time.time() - t_frame)
            attempt = self._attempt(cycle, view, grasp, tried, plan, free, views.used)
            attempt.perception_ms = perception_s * 1e3
            attempt.frame_to_grasp_ms = round(decided_ms, 1)
            attempt.frame_to_grasp_stages_ms = {k: round(v, 1) for k, v in stages.items()}
            return Look(attempt, "", False, views)
        if len(failures) == views.used:
            return Look(None, "no view could be used (" + "; ".join(failures) + ")", unreachable == views.used, views)
        return Look(None, NOTHING_GRASPABLE, False, views)

    def _frame_age(self, obs) -> float:
        """Robot-clock seconds from the frame's stamp to now (0 for a cell whose frames have none)."""
        stamp = getattr(obs, "stamp", None)
        now = self.cell.sim_time()
        if stamp is None or not np.isfinite(stamp) or not np.isfinite(now):
            return 0.0
        return max(0.0, float(now) - float(stamp))

    def _plan_grasp(self, cycle: Cycle, view: str, candidates: Sequence[Grasp]):
        """(grasp, planner calls, plan) for the first feasible of the view's candidates (at most
        max_candidates, none at a given-up spot); plan None when none is."""
        c = self.cell
        tried, plan, grasp = 0, None, None
        fresh = [g for g in candidates if not self._given_up(g)]
        if len(fresh) < len(candidates):
            self._enter(
                State.PLAN_GRASP,
                f"view {view}: {len(candidates) - len(fresh)} grasp(s) at spots where "
                f"{self.rules.approach_retries} approaches failed left out",
            )
        for grasp in fresh[: self.rules.max_candidates]:
            tried += 1
            cycle.calls += 1
            c.last_grasp_reached = None
            try:
                plan = self._step(State.PLAN_GRASP, c.plan_grasp, grasp)
            except StepFailed:
                plan = None
            cycle.reached += int(plan is not None or bool(c.last_grasp_reached))
            if plan is not None:
                break
        return grasp, tried, plan

    def _given_up(self, grasp: Grasp) -> bool:
        """The grasp lies at a spot where approach_retries approaches failed (a reflex on the
        approach leaves the fruit as it was, so the same grasp would fail again)."""
        retries = self.rules.approach_retries
        if retries <= 0 or grasp.position is None or not self._failed_spots:
            return False
        d = np.linalg.norm(np.asarray(self._failed_spots) - np.asarray(grasp.position, float), axis=1)
        return int(np.sum(d < self.rules.failed_spot_radius)) >= retries

    def _next_best_view(self, obs, seg, views: ViewQueue) -> None:
        """cell.next_view's choice goes next in the look, while it has choices left (no
        observation, no choice, a visited view, or a failed call: the predefined views go on)."""
        if obs is None or seg is None or views.nbv_left <= 0:
            return
        try:
            pick = self._step(State.NEXT_BEST_VIEW, self.cell.next_view, obs, seg, list(views.visited))
        except StepFailed as e:
            self._enter(State.GO_TO_VIEW, f"next-best-view failed ({e}): the predefined views")
            return
        if pick is not None:
            self._cycle.nbv.append(pick.record())
            views.insert_next(pick.view)
