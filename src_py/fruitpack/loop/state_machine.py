"""The picking loop as a ROS-free state machine (thesis 3.7, figure 3.11).

view -> capture -> segment -> grid -> choose target -> grasps (none: the next best view, then
the predefined views) ->
plan grasp (infeasible: the next candidate) -> execute -> close -> held? -> plan dispose
into the next free cell -> execute -> open -> return, until the grid is full, `max_placed`
fruit are placed, or no view gives a graspable fruit.

Everything the loop does to the world goes through a `PickingCell` (the ROS node's, the
simulation's, or a test's), each call under its state's timeout and retry limit. Every
attempt (the gripper closed on a target) is appended to attempts.jsonl as it ends, so a run
killed half way loses nothing and resumes with its placed count and filled cells."""

from __future__ import annotations

import enum
import json
import threading
import time
from concurrent.futures import ThreadPoolExecutor
from concurrent.futures import TimeoutError as FutureTimeout
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Callable, Dict, List, Optional, Sequence, Tuple

import numpy as np


class State(enum.Enum):
    GO_TO_VIEW = "go_to_view"
    CAPTURE = "capture"
    SEGMENT = "segment"
    DETECT_GRID = "detect_grid"
    GENERATE_GRASPS = "generate_grasps"
    NEXT_BEST_VIEW = "next_best_view"
    PLAN_GRASP = "plan_grasp"
    EXECUTE_GRASP = "execute_grasp"
    CLOSE = "close"
    CHECK_HELD = "check_held"
    PLAN_DISPOSE = "plan_dispose"
    EXECUTE_DISPOSE = "execute_dispose"
    OPEN = "open"
    RETURN = "return"
    PLAN_NUDGE = "plan_nudge"
    NUDGE = "nudge"
    DONE = "done"


@dataclass
class StepLimits:
    timeout_s: float
    retries: int  # further tries after the first


# Wall-clock limits per state; a state whose call waits on another node (CLOSE, OPEN) gets more
# than the ROS cell's own call timeout (loop.call_timeout, 20 s), so the cell reports first.
# A motion's own deadline is the cell's, on the robot's clock (call_timeout + 4 x the plan's
# duration, in sim time in the simulation), so that a loaded machine slowing the simulation
# does not end a dispose midway (and open the fingers over the crate wall); the motion
# states' wall limits are only the backstop for a clock that stopped.
MOTION_BACKSTOP_S = 240.0
DEFAULT_LIMITS: Dict[State, StepLimits] = {
    State.GO_TO_VIEW: StepLimits(MOTION_BACKSTOP_S, 1),
    State.CAPTURE: StepLimits(10.0, 2),
    State.SEGMENT: StepLimits(10.0, 1),
    State.DETECT_GRID: StepLimits(10.0, 1),
    State.GENERATE_GRASPS: StepLimits(20.0, 1),
    State.NEXT_BEST_VIEW: StepLimits(15.0, 0),
    State.PLAN_GRASP: StepLimits(20.0, 0),
    State.EXECUTE_GRASP: StepLimits(MOTION_BACKSTOP_S, 0),
    State.CLOSE: StepLimits(30.0, 1),
    State.CHECK_HELD: StepLimits(2.0, 1),
    State.PLAN_DISPOSE: StepLimits(20.0, 1),
    State.EXECUTE_DISPOSE: StepLimits(MOTION_BACKSTOP_S, 0),
    State.OPEN: StepLimits(30.0, 2),
    State.RETURN: StepLimits(MOTION_BACKSTOP_S, 1),
    State.PLAN_NUDGE: StepLimits(20.0, 0),
    State.NUDGE: StepLimits(MOTION_BACKSTOP_S, 0),
}


# A plan made before an outage is not run after it for these states: the grasp was planned
# on an observation from before, and the cycle starts over from a new one instead. (A dispose,
# return or view plan starts where the arm still is and touches no fruit but the one held.)
STALE_AFTER_OUTAGE = {State.EXECUTE_GRASP}

DISPOSE_CELLS_TRIED = 3  # free cells planned for, in order, before a held fruit is given up
NOTHING_GRASPABLE = "no graspable fruit from any view"


class StepFailed(RuntimeError):
    """A cell call that could not be done (the reason is the message)."""


class ReflexStop(StepFailed):
    """A step ended by a collision reflex (the robot was recovered): an attempt has failed; a
    nudge has been made as far as it went."""


class NothingGraspable(StepFailed):
    """The call worked and found nothing to grasp (no fruit segmented, no grasp on any)."""


class DependencyDown(StepFailed):
    """Something the step needs is not there (a node that died or does not answer, a camera
    that sends no fresh frames). Not a failure of the step: the loop waits with backoff, says
    so in its state, and runs the step again once the dependency is back, up to
    `PickingLoop.dependency_wait_s`."""


@dataclass
class Backoff:
    """Waits between tries while a dependency is down: first_s, doubling, at most max_s."""
    first_s: float = 0.5
    max_s: float = 8.0

    def delay(self, tries: int) -> float:
        return min(self.max_s, self.first_s * 2.0 ** tries)


@dataclass
class Grasp:
    """One candidate as the loop sees it: opaque to the loop but for its target and score."""
    target: int
    score: float
    payload: object = None
    position: Optional[Sequence[float]] = None  # world x, y, z of the grasp (cells that know it)


@dataclass
class Attempt:
    index: int
    view: str
    target: int
    grasp_score: float
    candidates_tried: int  # planner calls on this view until one was feasible (the last)
    held: bool
    placed: bool
    dropped: bool
    cell: Optional[int]
    reason: str
    grip_width: float
    views_used: int
    sim_time_s: float
    wall_s: float
    started_wall: float
    perception_ms: float = 0.0  # wall time of segmentation and grasp detection on the view used
    approach_error_mm: float = 0.0  # TCP to grasp pose when the fingers closed (cells that measure it)
    closed: bool = True  # the gripper closed on the target (SPEC's attempt); False: the approach failed
    planner_calls: int = 0  # grasps sent to the planner since the last attempt, every view
    planner_reached: int = 0  # of them, grasps the planner reached (SPEC: final error under the threshold)
    dependency_wait_s: float = 0.0  # wall time this attempt spent waiting for a dependency to come back
    dependency_waits: List[str] = field(default_factory=list)  # what was down, one entry per outage
    # Where the attempt's time went: wall and robot-clock (sim) seconds per state, every view
    # and every try of the cycle included, so that a slow loop shows which step to make faster.
    state_wall_s: Dict[str, float] = field(default_factory=dict)
    state_sim_s: Dict[str, float] = field(default_factory=dict)
    nudges: int = 0  # fruit nudged away from a crate wall during the cycle, before this attempt's grasp
    # The cell of a dispose that stopped on its way (a collision reflex): the fingers still open
    # where the arm stopped, often over that cell, so the fruit may lie there; later attempts skip it.
    cell_tried: Optional[int] = None
    grasp_position: Optional[List[float]] = None  # world x, y, z of the grasp, where the cell gave it
    contact_stops: List[str] = field(default_factory=list)  # guarded motions ended by contact ("grasp", "dispose")


class PickingCell:
    """What the loop needs from the world. Each method returns its result or raises
    StepFailed; the loop runs each under the state's timeout."""

    views: Sequence[str] = ("top",)
    # Where the arm goes when no view can be reached from where it is; then the views are tried
    # once more from there. None: the loop ends ("no view could be used").
    recovery_view: Optional[str] = None

    def go_to_view(self, view: str) -> None: raise NotImplementedError
    def capture(self): raise NotImplementedError  # an observation taken after the motion ended
    def segment(self, observation): raise NotImplementedError
    def detect_grid(self, observation) -> List[int]: raise NotImplementedError  # free cells, in fill order
    def grasps(self, observation, segmentation) -> List[Grasp]: raise NotImplementedError  # best first

    def next_view(self, observation, segmentation, visited: Sequence[str]) -> Optional[str]:
        """The view to look from next after this one gave nothing to pick (next-best-view), or
        None for the predefined order; `visited` are this cycle's views so far, oldest first."""
        return None
    def plan_grasp(self, grasp: Grasp): raise NotImplementedError  # a plan, or None when infeasible
    # Set by plan_grasp: whether the planner reached the grasp (final error under the feasibility
    # threshold), also when it refused the plan for a collision or a crooked approach. Left None:
    # a plan returned means reached, None not.
    last_grasp_reached: Optional[bool] = None
    def execute(self, plan) -> None: raise NotImplementedError
    def close_gripper(self) -> float: raise NotImplementedError  # the width it closed to, m
    def is_held(self, width: float) -> bool: raise NotImplementedError
    def plan_dispose(self, cell: int): raise NotImplementedError
    def still_held(self) -> bool: raise NotImplementedError  # after the dispose motion
    def open_gripper(self) -> None: raise NotImplementedError
    def return_home(self) -> None: raise NotImplementedError
    def sim_time(self) -> float: return 0.0

    def take_contact_stops(self) -> List[str]:
        """The guarded motions ("grasp", "dispose") that stopped on contact since the last call
        (cells without a contact guard: none)."""
        return []

    def plan_nudge(self, observation, segmentation, earlier):
        """When no view gives a grasp: a plan that rolls a fruit away from a crate wall (closed
        fingers, fruitpack.loop.nudge), run with execute(); None when nothing is to be nudged
        or no nudge is feasible. earlier: the plans of the nudges this cycle made, oldest first
        (a fruit still where one left it is pushed another way). The next cycle starts at the
        first view."""
        return None


@dataclass
class LoopResult:
    attempts: List[Attempt]
    placed: int
    stop_reason: str
    wall_s: float
    unattempted_planner_calls: int = 0  # sent after the last attempt, none feasible
    unattempted_planner_reached: int = 0  # of them, reached but refused (collision, crooked approach)


@dataclass
class PickingLoop:
    cell: PickingCell
    attempts_path: Optional[Path] = None
    max_placed: int = 1_000
    max_candidates: int = 5  # planner calls per target before the next view
    min_grasp_score: float = 0.0  # a view whose best grasp scores less: the other views first, then the best of them
    max_nbv_views: int = 2  # views a cycle takes from cell.next_view before only the predefined ones are left
    max_consecutive_failures: int = 0  # > 0: stop after this many attempts in a row placed nothing (VGN's rule)
    max_nudges: int = 0  # nudges a cycle may make when no view gives a grasp, before the loop ends
    # > 0: a spot where this many approaches failed (a collision reflex, a blocked approach) is
    # not approached again; the loop takes other grasps, other views, then nudges.
    approach_retries: int = 0
    failed_spot_radius: float = 0.02  # m: grasps this close to a failed approach's are at its spot
    dependency_wait_s: float = 600.0  # longest wait for one dependency to come back before the step fails
    backoff: Backoff = field(default_factory=Backoff)
    limits: Dict[State, StepLimits] = field(default_factory=lambda: dict(DEFAULT_LIMITS))
    on_state: Optional[Callable[[State, str], None]] = None
    on_attempt: Optional[Callable[[Attempt], None]] = None

    def __post_init__(self):
        self._pause = threading.Event()
        self._pause.set()  # set = running
        self._stop = threading.Event()
        self._pool = ThreadPoolExecutor(max_workers=1)
        self.state = State.GO_TO_VIEW
        self._calls = 0  # planner calls of the cycle under way
        self._reached = 0  # of them, grasps the planner reached
        self._waited_s = 0.0  # dependency waits of the cycle under way
        self._waits: List[str] = []
        self._state_wall: Dict[str, float] = {}  # per state, for the cycle under way
        self._state_sim: Dict[str, float] = {}
        self._nudge_on = None  # (observation, segmentation) of the cycle's first view that segmented fruit
        self._weak_views: List[Tuple[float, str]] = []  # the last look's views with only weak grasps
        self._views_used = 0  # views the last look went to
        self._failed_spots: List[np.ndarray] = []  # grasp positions of approaches that failed
        self.waiting = ""  # what the loop waits for now ("" while nothing is down)

    # ------------------------------------------------------------- control
    def pause(self):
        self._pause.clear()

    def resume(self):
        self._pause.set()

    def stop(self):
        self._stop.set()
        self._pause.set()

    # ------------------------------------------------------------- steps
    def _enter(self, state: State, note: str = ""):
        self.state = state
        if self.on_state:
            self.on_state(state, note)

    def _step(self, state: State, fn: Callable, *args):
        """fn(*args) under the state's timeout, retried up to its limit; the last failure's
        reason is raised as StepFailed. A DependencyDown uses no retry: the step waits with
        backoff and runs again once the dependency answers (up to dependency_wait_s)."""
        self._pause.wait()
        wall0, sim0 = time.time(), self.cell.sim_time()
        try:
            return self._try_step(state, fn, *args)
        finally:
            key = state.value
            self._state_wall[key] = self._state_wall.get(key, 0.0) + time.time() - wall0
            self._state_sim[key] = self._state_sim.get(key, 0.0) + self.cell.sim_time() - sim0

    def _try_step(self, state: State, fn: Callable, *args):
        self._enter(state)
        lim = self.limits[state]
        reason, kind = "", StepFailed
        tries, down_since, waits = 0, None, 0
        while tries <= lim.retries:
            if down_since is not None and state in STALE_AFTER_OUTAGE:
                self._back_up(state, down_since)
                raise StepFailed(f"{state.value}: not run, planned before the outage ({self._waits[-1]})")
            future = self._pool.submit(fn, *args)
            try:
                result = future.result(timeout=lim.timeout_s)
                self._back_up(state, down_since)
                return result
            except FutureTimeout:
                reason = f"{state.value} timed out after {lim.timeout_s:g} s"
                # the stuck call keeps the worker; later steps get a fresh one
                self._pool.shutdown(wait=False)
                self._pool = ThreadPoolExecutor(max_workers=1)
            except DependencyDown as e:
                now = time.time()
                if down_since is None:
                    down_since = now
                    self._waits.append(f"{state.value}: {e}")
                if now - down_since >= self.dependency_wait_s:
                    self._back_up(state, down_since)
                    raise StepFailed(f"{state.value}: {e} (waited {now - down_since:.0f} s)")
                delay = self.backoff.delay(waits)
                waits += 1
                self.waiting = str(e)
                self._enter(state, f"waiting: {e}; next try in {delay:.2f} s")
                if self._stop.wait(delay):
                    self._back_up(state, down_since)
                    raise StepFailed(f"{state.value}: stopped while waiting ({e})")
                continue
            except NothingGraspable as e:
                self._back_up(state, down_since)
                raise NothingGraspable(f"{state.value}: {e}")  # an answer: asking again gives the same
            except StepFailed as e:
                reason, kind = f"{state.value}: {e}", type(e)
            tries += 1
        self._back_up(state, down_since)
        raise kind(reason)

    def _back_up(self, state: State, down_since: Optional[float]):
        if down_since is not None:
            waited = time.time() - down_since
            self._waited_s += waited
            self.waiting = ""
            self._enter(state, f"resumed after {waited:.1f} s")

    # ------------------------------------------------------------- bookkeeping
    def _previous(self) -> List[dict]:
        if self.attempts_path is None or not self.attempts_path.exists():
            return []
        return [json.loads(line) for line in self.attempts_path.read_text().splitlines() if line.strip()]

    def _record(self, attempt: Attempt):
        if self.attempts_path is not None:
            self.attempts_path.parent.mkdir(parents=True, exist_ok=True)
            with open(self.attempts_path, "a") as f:
                f.write(json.dumps(asdict(attempt)) + "\n")
                f.flush()

    # ------------------------------------------------------------- the loop
    def run(self) -> LoopResult:
        t_start = time.time()
        previous = self._previous()
        attempts: List[Attempt] = []
        placed = sum(a["placed"] for a in previous)
        used_cells = {a["cell"] for a in previous if a["placed"]} | \
            {a["cell_tried"] for a in previous if a.get("cell_tried") is not None}
        index = len(previous)
        self._failed_spots = [np.asarray(a["grasp_position"], float) for a in previous
                              if not a.get("closed", True) and a.get("grasp_position") is not None]
        failures_in_a_row = 0
        for a in previous:
            if a.get("closed", True):
                failures_in_a_row = 0 if a["placed"] else failures_in_a_row + 1
        stop_reason = ""
        while not stop_reason:
            if self._stop.is_set():
                stop_reason = "stopped"
                break
            if placed >= self.max_placed:
                stop_reason = f"{placed} fruit placed"
                break
            if 0 < self.max_consecutive_failures <= failures_in_a_row:
                stop_reason = f"{failures_in_a_row} failed attempts in a row"
                break
            attempt, stop_reason = self._one_cycle(index, used_cells)
            if attempt is None:
                break
            attempts.append(attempt)
            self._record(attempt)
            if self.on_attempt:
                self.on_attempt(attempt)
            index += 1
            if attempt.closed:  # a blocked approach is not an attempt (SPEC)
                failures_in_a_row = 0 if attempt.placed else failures_in_a_row + 1
            if attempt.placed:
                placed += 1
                used_cells.add(attempt.cell)
            if attempt.cell_tried is not None:
                used_cells.add(attempt.cell_tried)
            if not attempt.closed and attempt.grasp_position is not None:
                self._failed_spots.append(np.asarray(attempt.grasp_position, float))
        self._enter(State.DONE, stop_reason)
        self._pool.shutdown(wait=False)
        return LoopResult(attempts, placed, stop_reason, time.time() - t_start, self._calls, self._reached)

    def _one_cycle(self, index: int, used_cells: set) -> Tuple[Optional[Attempt], str]:
        """One attempt, or None and the reason the loop ends."""
        c = self.cell
        t0, sim0 = time.time(), c.sim_time()
        self._calls = self._reached = 0
        self._waited_s, self._waits = 0.0, []
        self._state_wall, self._state_sim = {}, {}
        self._nudge_on = None
        # While a nudge is left to make, grasps scoring under min_grasp_score wait: a fruit rolled
        # off the wall may give a good one.
        attempt, reason, unreachable = self._look(index, used_cells, t0, sim0, take_weak=self.max_nudges == 0)
        earlier = 0  # views of the cycle's looks before the last
        made = []  # the plans of the cycle's nudges
        while attempt is None and reason == NOTHING_GRASPABLE and len(made) < self.max_nudges:
            failed = self._nudge(made)
            if failed is None:
                break  # nothing to nudge
            if failed:
                reason += f"; the nudge failed ({failed})"
                break
            self._nudge_on = None
            earlier += self._views_used
            attempt, reason, unreachable = self._look(index, used_cells, t0, sim0,
                                                      take_weak=len(made) >= self.max_nudges)
        if attempt is None and reason == NOTHING_GRASPABLE and self._weak_views:
            # Nothing (more) to nudge: the best of the weak grasps the views gave.
            earlier += self._views_used
            attempt, reason, unreachable = self._look(index, used_cells, t0, sim0,
                                                      order=[(max(self._weak_views)[1], True)])
        if made and attempt is None:
            reason += f" ({len(made)} nudge{'s' if len(made) > 1 else ''} before)"
        if attempt is not None:
            attempt.nudges = len(made)
        if unreachable and c.recovery_view:
            # Plans from an odd pose (an arm left at a far tray cell) can all fail where the
            # same views are reachable from a pose the loop knows.
            self._enter(State.GO_TO_VIEW, f"no view reachable from here: through the {c.recovery_view} view")
            try:
                self._step(State.GO_TO_VIEW, c.go_to_view, c.recovery_view)
            except StepFailed as e:
                return None, f"{reason}; nor the {c.recovery_view} view ({e})"
            earlier = 0  # the views could not be reached: none was used
            attempt, reason, _ = self._look(index, used_cells, t0, sim0)
        if attempt is not None:
            attempt.views_used += earlier
        return attempt, reason

    def _nudge(self, made: list) -> Optional[str]:
        """A nudge from the last look's first segmented view: "" once made (its plan appended
        to `made`, the plans of the cycle's nudges), None when there is nothing to nudge, else
        why its plan or motion failed (the loop then ends)."""
        if self._nudge_on is None:
            return None
        plan = None
        try:
            plan = self._step(State.PLAN_NUDGE, self.cell.plan_nudge, *self._nudge_on, list(made))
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
            made.append(plan)
            return ""
        except StepFailed as e:
            self._enter(State.NUDGE, f"nudge failed: {e}")
            return str(e)
        made.append(plan)
        return ""

    def _look(self, index: int, used_cells: set, t0: float, sim0: float, take_weak: bool = True,
              order: Optional[List[Tuple[str, bool]]] = None) -> Tuple[Optional[Attempt], str, bool]:
        """The views in turn until one gives a feasible grasp plan: the attempt, or None and the
        reason the loop ends, and whether every view failed at the motion to it. Views whose
        best grasp is weak (under min_grasp_score) are gone back to at the end, the best first;
        with take_weak False they are left in self._weak_views instead. `order`: (view, accept
        weak grasps) to look from instead of cell.views."""
        c = self.cell
        views_used = 0
        unreachable = 0  # views whose motion failed
        failures = []  # views that could not be looked at or asked (not "nothing graspable")
        self._views_used = 0
        weak = self._weak_views = []  # (best score, view) of views whose grasps all scored below min_grasp_score
        order = list(order) if order is not None else [(v, False) for v in c.views]
        visited: List[str] = []
        nbv_views = 0
        k = 0
        while k < len(order) or (weak and take_weak and not order[-1][1]):
            if k == len(order):  # every view tried: back to the one with the best weak grasp
                order.append((max(weak)[1], True))
            view, accept_weak = order[k]
            k += 1
            if view in visited and not accept_weak:
                continue  # a predefined view next-best-view already chose
            views_used += 1
            self._views_used = views_used
            visited.append(view)
            obs = seg = None

            def next_best():
                """Puts next-best-view's choice after this view, when it has one."""
                nonlocal nbv_views
                if nbv_views < self.max_nbv_views:
                    chosen = self._next_best_view(obs, seg, visited)
                    if chosen:
                        nbv_views += 1
                        order.insert(k, (chosen, False))

            moved = False
            try:
                self._step(State.GO_TO_VIEW, c.go_to_view, view)
                moved = True
                obs = self._step(State.CAPTURE, c.capture)
                t_seg = time.time()
                seg = self._step(State.SEGMENT, c.segment, obs)
                if self._nudge_on is None:
                    self._nudge_on = (obs, seg)
                perception_s = time.time() - t_seg
                free = [f for f in self._step(State.DETECT_GRID, c.detect_grid, obs) if f not in used_cells]
                if not free:
                    return None, "the tray grid is full", False
                t_grasp = time.time()
                candidates = self._step(State.GENERATE_GRASPS, c.grasps, obs, seg)
                perception_s += time.time() - t_grasp
            except StepFailed as e:
                self._enter(State.GO_TO_VIEW, f"view {view}: {e}")
                if not isinstance(e, NothingGraspable):
                    failures.append(f"{view}: {e}")
                    unreachable += int(not moved)
                else:
                    next_best()
                continue
            if candidates and candidates[0].score < self.min_grasp_score and not accept_weak:
                weak.append((candidates[0].score, view))
                self._enter(State.GO_TO_VIEW, f"view {view}: best grasp scores {candidates[0].score:.2f} "
                                              f"(< {self.min_grasp_score:g}): the next view first")
                next_best()
                continue
            tried, plan, grasp = 0, None, None
            fresh = [g for g in candidates if not self._given_up(g)]
            if len(fresh) < len(candidates):
                self._enter(State.PLAN_GRASP, f"view {view}: {len(candidates) - len(fresh)} grasp(s) at spots where "
                                              f"{self.approach_retries} approaches failed left out")
            for grasp in fresh[: self.max_candidates]:
                tried += 1
                self._calls += 1
                c.last_grasp_reached = None
                try:
                    plan = self._step(State.PLAN_GRASP, c.plan_grasp, grasp)
                except StepFailed:
                    plan = None
                self._reached += int(plan is not None or bool(c.last_grasp_reached))
                if plan is not None:
                    break
            if plan is None:
                next_best()
                continue  # nothing feasible from this view: the next one
            attempt = self._attempt(index, view, grasp, tried, plan, free, views_used, t0, sim0)
            attempt.perception_ms = perception_s * 1e3
            return attempt, "", False
        if len(failures) == views_used:
            return None, "no view could be used (" + "; ".join(failures) + ")", unreachable == views_used
        return None, NOTHING_GRASPABLE, False

    def _given_up(self, grasp: Grasp) -> bool:
        """The grasp lies at a spot where approach_retries approaches failed (a reflex on the
        approach leaves the fruit as it was, so the same grasp would fail again)."""
        if self.approach_retries <= 0 or grasp.position is None or not self._failed_spots:
            return False
        d = np.linalg.norm(np.asarray(self._failed_spots) - np.asarray(grasp.position, float), axis=1)
        return int(np.sum(d < self.failed_spot_radius)) >= self.approach_retries

    def _next_best_view(self, obs, seg, visited: List[str]) -> Optional[str]:
        """cell.next_view's choice, or None (no observation, no choice, a visited view, or the
        call failed: the predefined views go on)."""
        if obs is None or seg is None:
            return None
        try:
            chosen = self._step(State.NEXT_BEST_VIEW, self.cell.next_view, obs, seg, list(visited))
        except StepFailed as e:
            self._enter(State.GO_TO_VIEW, f"next-best-view failed ({e}): the predefined views")
            return None
        return chosen if chosen and chosen not in visited else None

    def _plan_dispose(self, free: Sequence[int]):
        """The dispose into the first free cell the planner can reach (a transfer that would carry
        the fruit through a crate wall towards one cell may clear it towards the next)."""
        first = None
        for cell in free[:DISPOSE_CELLS_TRIED]:
            try:
                return self._step(State.PLAN_DISPOSE, self.cell.plan_dispose, cell), cell
            except StepFailed as e:
                first = first or e
        raise first

    def _attempt(self, index, view, grasp, tried, plan, free, views_used, t0, sim0) -> Attempt:
        c = self.cell
        cell = None  # the one planned for, once a dispose is planned
        cell_tried = None  # the cell of a dispose that set off and has not ended
        held = placed = dropped = closed = False
        width, reason, approach_error = 0.0, "", 0.0
        try:
            self._step(State.EXECUTE_GRASP, c.execute, plan)
            approach_error = float(getattr(c, "approach_error_mm", 0.0))
            width = float(self._step(State.CLOSE, c.close_gripper))
            closed = True
            held = bool(self._step(State.CHECK_HELD, c.is_held, width))
            if not held:
                reason = "nothing held after closing"
            else:
                dispose, cell = self._plan_dispose(free)
                cell_tried = cell
                self._step(State.EXECUTE_DISPOSE, c.execute, dispose)
                cell_tried = None  # the dispose ran to its end: the check tells placed from dropped
                if self._step(State.CHECK_HELD, c.still_held):
                    placed, reason = True, "placed"
                else:
                    dropped, reason = True, "dropped during disposal"
        except StepFailed as e:
            reason = str(e)
        for state, fn in ((State.OPEN, c.open_gripper), (State.RETURN, c.return_home)):
            try:
                self._step(state, fn)
            except StepFailed as e:
                reason += f"; {e}"
        calls, reached, self._calls, self._reached = self._calls, self._reached, 0, 0
        contact_stops = list(c.take_contact_stops())
        return Attempt(index, view, grasp.target, float(grasp.score), tried, held, placed, dropped,
                       cell if placed else None, reason, width, views_used, c.sim_time() - sim0,
                       time.time() - t0, t0, approach_error_mm=approach_error, closed=closed, planner_calls=calls,
                       planner_reached=reached, dependency_wait_s=self._waited_s, dependency_waits=list(self._waits),
                       state_wall_s=_rounded(self._state_wall), state_sim_s=_rounded(self._state_sim),
                       cell_tried=cell_tried, contact_stops=contact_stops,
                       grasp_position=None if grasp.position is None else [float(v) for v in grasp.position])


def _rounded(seconds: Dict[str, float]) -> Dict[str, float]:
    return {k: round(v, 3) for k, v in seconds.items()}
