"""A shift's waits (loop.continuous): a full tray waited out until a new one is seen, a crate with
nothing to pick until a refill is. Each look is one step of the loop's StepRunner (its timeout,
retries and stop apply); the wait lasts until it ends or the loop is stopped."""

from __future__ import annotations

from fruitpack.loop.cell import PickingCell
from fruitpack.loop.errors import StepFailed
from fruitpack.loop.steps import State, StepRunner

NOTHING_GRASPABLE = "no graspable fruit from any view"
TRAY_FULL = "the tray grid is full"


def wait_out(steps: StepRunner, cell: PickingCell, reason: str) -> bool:
    """True once what `reason` waits for came (a new tray, a refill); False when the loop was
    stopped meanwhile, the cell cannot wait (NotImplementedError), a look failed past its
    retries, or the reason is neither: the loop then ends with it."""
    if reason == TRAY_FULL:
        state, note, look = State.WAIT_TRAY, "the tray is full: waiting for a new one", cell.new_tray_seen
    elif reason.startswith(NOTHING_GRASPABLE):
        state, note, look = State.WAIT_FRUIT, "nothing to pick: waiting for a refill", cell.fruit_seen
    else:
        return False
    first = None
    try:
        # The crate's count before the wait is announced: a refill that comes as soon as it is
        # (the sim's operator acts on the announcement) is then more than the first look saw.
        if state is State.WAIT_FRUIT:
            first = steps.run(state, look)
        steps.enter(state, note)
        while not steps.stopped:
            seen = steps.run(state, look)
            if state is State.WAIT_TRAY and seen:
                steps.enter(state, "a new tray: its grid next")
                return True
            if state is State.WAIT_FRUIT:
                if seen > first:
                    steps.enter(state, f"{seen} fruit seen in the crate (were {first}): picking again")
                    measure_crate(steps, cell)
                    return True
    except NotImplementedError:
        return False
    except StepFailed as e:
        steps.enter(state, f"the wait ended: {e}")
    return False


def measure_crate(steps: StepRunner, cell: PickingCell) -> None:
    """The crate measured where it stands (a shift's start, a refill: put back by hand), the
    finding in the state's note; a failed measurement keeps the pose in force and is said."""
    try:
        found = steps.run(State.MEASURE_CRATE, cell.crate_refilled)
    except StepFailed as e:
        steps.enter(State.MEASURE_CRATE, str(e))
        return
    if found:
        steps.enter(State.MEASURE_CRATE, found)
