"""The picking loop's states and how one step runs: under its state's wall-clock timeout, retried
up to its limit, and, while a dependency is down, waited for with backoff (no retry used,
nothing commanded). A `StepRunner` also keeps where the cycle's time went, state by state."""

from __future__ import annotations

import enum
import threading
import time
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from concurrent.futures import TimeoutError as FutureTimeout
from dataclasses import dataclass, field

from fruitpack.loop.errors import DependencyDown, NothingGraspable, StepFailed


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
    INSPECT = "inspect"  # grading: the held fruit carried to the inspection, seen and graded
    PLAN_REJECT = "plan_reject"  # grading: the way to the reject area
    PLAN_DISPOSE = "plan_dispose"
    EXECUTE_DISPOSE = "execute_dispose"
    OPEN = "open"
    RETURN = "return"
    PLAN_NUDGE = "plan_nudge"
    NUDGE = "nudge"
    CHECK_TRAY = "check_tray"  # the tray seen again before it is called full: cells emptied since
    MEASURE_CRATE = "measure_crate"  # a shift: the crate measured where it stands (at the start, after a refill)
    WAIT_TRAY = "wait_tray"  # a shift: the tray is full, a new one is waited for
    WAIT_FRUIT = "wait_fruit"  # a shift: nothing to pick in the crate, a refill is waited for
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
DEFAULT_LIMITS: dict[State, StepLimits] = {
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
    State.INSPECT: StepLimits(MOTION_BACKSTOP_S, 0),  # a motion to the station and a look
    State.PLAN_REJECT: StepLimits(20.0, 1),
    State.PLAN_DISPOSE: StepLimits(20.0, 1),
    State.EXECUTE_DISPOSE: StepLimits(MOTION_BACKSTOP_S, 0),
    State.OPEN: StepLimits(30.0, 2),
    State.RETURN: StepLimits(MOTION_BACKSTOP_S, 1),
    State.PLAN_NUDGE: StepLimits(20.0, 0),
    State.NUDGE: StepLimits(MOTION_BACKSTOP_S, 0),
    State.CHECK_TRAY: StepLimits(MOTION_BACKSTOP_S, 1),  # a motion to the grid view and a look
    State.MEASURE_CRATE: StepLimits(MOTION_BACKSTOP_S, 1),  # a motion to the first view, a look, the fit
    # One look of a wait (a motion to the view included); the wait itself lasts until it ends.
    State.WAIT_TRAY: StepLimits(MOTION_BACKSTOP_S, 2),
    State.WAIT_FRUIT: StepLimits(MOTION_BACKSTOP_S, 2),
}

# A plan made before an outage is not run after it for these states: the grasp was planned
# on an observation from before, and the cycle starts over from a new one instead. (A dispose,
# return or view plan starts where the arm still is and touches no fruit but the one held.)
STALE_AFTER_OUTAGE = {State.EXECUTE_GRASP}


@dataclass
class Backoff:
    """Waits between tries while a dependency is down: first_s, doubling, at most max_s."""

    first_s: float = 0.5
    max_s: float = 8.0

    def delay(self, tries: int) -> float:
        return min(self.max_s, self.first_s * 2.0**tries)


@dataclass
class StepRecord:
    """One cycle's account of its steps: dependency waits and wall and robot-clock seconds per state."""

    waited_s: float = 0.0
    waits: list[str] = field(default_factory=list)  # what was down, one entry per outage
    wall_s: dict[str, float] = field(default_factory=dict)
    sim_s: dict[str, float] = field(default_factory=dict)


# The states that move the arm or the fingers: in step mode each waits for the operator's go
# (a shift's waits may move the arm to the view they look from).
MOTION_STATES = frozenset(
    {
        State.GO_TO_VIEW,
        State.EXECUTE_GRASP,
        State.CLOSE,
        State.EXECUTE_DISPOSE,
        State.INSPECT,
        State.OPEN,
        State.RETURN,
        State.NUDGE,
        State.CHECK_TRAY,
        State.MEASURE_CRATE,
        State.WAIT_TRAY,
        State.WAIT_FRUIT,
    }
)


class StepRunner:
    """Runs the loop's steps one at a time on a worker thread, so that a call that hangs is left
    behind at its timeout (the worker with it) and the loop goes on. pause() holds the next step;
    stop() ends a wait for a dependency. In step mode (a first pick on a new cell) every motion
    waits for go() first, announced as its state's note."""

    def __init__(
        self,
        limits: dict[State, StepLimits],
        backoff: Backoff,
        dependency_wait_s: float,
        sim_time: Callable[[], float],
        on_state: Callable[[State, str], None] | None = None,
    ):
        self.limits, self.backoff, self.dependency_wait_s = limits, backoff, dependency_wait_s
        self.sim_time, self.on_state = sim_time, on_state
        self.state = State.GO_TO_VIEW
        self.waiting = ""  # what the loop waits for now ("" while nothing is down)
        self.record = StepRecord()
        self._pause = threading.Event()
        self._pause.set()  # set = running
        self._stop = threading.Event()
        self.step_mode = False
        self._go = threading.Event()
        self._pool = ThreadPoolExecutor(max_workers=1)

    def pause(self):
        self._pause.clear()

    def resume(self):
        self._pause.set()

    def stop(self):
        self._stop.set()
        self._pause.set()
        self._go.set()

    def go(self):
        """In step mode: let the next motion run (the one waiting, or the next to come)."""
        self._go.set()

    @property
    def stopped(self) -> bool:
        return self._stop.is_set()

    def close(self):
        self._pool.shutdown(wait=False)

    def new_record(self) -> StepRecord:
        """A fresh account for the cycle that starts; the one it replaces is returned."""
        old, self.record = self.record, StepRecord()
        return old

    def enter(self, state: State, note: str = ""):
        self.state = state
        if self.on_state:
            self.on_state(state, note)

    def run(self, state: State, fn: Callable, *args):
        """fn(*args) under the state's timeout, retried up to its limit; the last failure's
        reason is raised as StepFailed. A DependencyDown uses no retry: the step waits with
        backoff and runs again once the dependency answers (up to dependency_wait_s)."""
        self._pause.wait()
        if self.step_mode and state in MOTION_STATES and not self._stop.is_set():
            self.enter(state, "step mode: waiting for the operator's go")
            self._go.wait()
            self._go.clear()
            if self._stop.is_set():
                raise StepFailed(f"{state.value}: stopped before the motion (step mode)")
        wall0, sim0 = time.time(), self.sim_time()
        try:
            return self._try(state, fn, *args)
        finally:
            key, r = state.value, self.record
            r.wall_s[key] = r.wall_s.get(key, 0.0) + time.time() - wall0
            r.sim_s[key] = r.sim_s.get(key, 0.0) + self.sim_time() - sim0

    def _try(self, state: State, fn: Callable, *args):
        self.enter(state)
        lim = self.limits[state]
        reason, last = "", None  # the last failure, raised again with the state in its message
        tries, down_since, waits = 0, None, 0
        while tries <= lim.retries:
            if down_since is not None and state in STALE_AFTER_OUTAGE:
                self._back_up(state, down_since)
                raise StepFailed(f"{state.value}: not run, planned before the outage ({self.record.waits[-1]})")
            future = self._pool.submit(fn, *args)
            try:
                result = future.result(timeout=lim.timeout_s)
                self._back_up(state, down_since)
                return result
            except FutureTimeout:
                reason, last = f"{state.value} timed out after {lim.timeout_s:g} s", None
                # the stuck call keeps the worker; later steps get a fresh one
                self._pool.shutdown(wait=False)
                self._pool = ThreadPoolExecutor(max_workers=1)
            except DependencyDown as e:
                now = time.time()
                if down_since is None:
                    down_since = now
                    self.record.waits.append(f"{state.value}: {e}")
                if now - down_since >= self.dependency_wait_s:
                    self._back_up(state, down_since)
                    raise StepFailed(f"{state.value}: {e} (waited {now - down_since:.0f} s)") from None
                delay = self.backoff.delay(waits)
                waits += 1
                self.waiting = str(e)
                self.enter(state, f"waiting: {e}; next try in {delay:.2f} s")
                if self._stop.wait(delay):
                    self._back_up(state, down_since)
                    raise StepFailed(f"{state.value}: stopped while waiting ({e})") from None
                continue
            except NothingGraspable as e:
                self._back_up(state, down_since)
                raise NothingGraspable(f"{state.value}: {e}") from None  # an answer: asking again gives the same
            except StepFailed as e:
                reason, last = f"{state.value}: {e}", e
            tries += 1
        self._back_up(state, down_since)
        if last is None:
            raise StepFailed(reason)
        last.args = (reason,)  # the same class and fields (a slip's `held`), the state named
        raise last

    def _back_up(self, state: State, down_since: float | None):
        if down_since is not None:
            waited = time.time() - down_since
            self.record.waited_s += waited
            self.waiting = ""
            self.enter(state, f"resumed after {waited:.1f} s")
