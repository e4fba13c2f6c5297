"""A dispose watched for the held fruit slipping (issue 32): the watch the cell's run asks while
the arm carries, and what follows a slip: a fruit still between the fingers is carried back over
the crate (it is let go there by the attempt's open step), one that fell is reported as dropped.
Either way the arm stops where the slip was caught rather than carrying nothing to the tray."""

from __future__ import annotations

import logging
from collections.abc import Callable

import numpy as np

from fruitpack.loop import io
from fruitpack.loop.arm import TCP_FRAME, settled_pose
from fruitpack.loop.errors import SlipInCarry, StepFailed
from fruitpack.loop.settings import LoopSettings, release_pose
from fruitpack.loop.slip import CarryWatch

log = logging.getLogger(__name__)

PUT_BACK_ABOVE_RIM = 0.10  # m: the TCP over the crate's rim when a slipped fruit is let go (it hangs ~5 cm below)


def carry_watch(
    cell_io: io.CellIO, s: LoopSettings, grasp_world: np.ndarray, release_world: np.ndarray | None
) -> Callable[[], str | None] | None:
    """The watch for a dispose from `grasp_world` to `release_world` (None when slips are not
    watched or no finger width has come): the fingers' width, F_ext in world axes and the TCP's
    height, each poll."""
    width0 = cell_io.finger_width()
    if s.slip is None or width0 is None:
        return None
    release_z = -np.inf if release_world is None else float(release_world[2, 3])
    watch = CarryWatch(s.slip, width0, float(grasp_world[2, 3]), release_z)
    nowhere = np.full(3, np.nan)

    def poll() -> str | None:
        try:
            T, _ = cell_io.hand_pose(TCP_FRAME)
        except LookupError:
            return None
        width = cell_io.finger_width()
        force = cell_io.hand_force_world()
        return watch.update(
            cell_io.now(), float("nan") if width is None else width, nowhere if force is None else force, float(T[2, 3])
        )

    return poll


def over_crate(cell, T_from) -> np.ndarray:
    """Where a held fruit is let go back into the crate: PUT_BACK_ABOVE_RIM over the middle of
    its rim, straight down, the fingers closing as near T_from's axis as a release allows."""
    lo, hi = cell.g.crate.inner_bounds()
    return release_pose(np.array([*(lo[:2] + hi[:2]) / 2, hi[2]]), T_from, PUT_BACK_ABOVE_RIM)


def after_slip(cell, why: str):
    """Raises SlipInCarry: the fruit still held is first carried back over the crate (the
    return then starts there); one that fell is left where it lies."""
    width = cell.io.finger_width()
    if width is None or width < cell.s.held_min_width:
        raise SlipInCarry(f"slipped in the carry ({why}): the fruit fell", held=False)
    over = over_crate(cell, cell.grasp_world)
    try:
        tcp = settled_pose(cell.io, TCP_FRAME)
        res = cell.plan(io.DISPOSE, [tcp, over], opening=cell.carry_opening())
        if not res.feasible:
            raise StepFailed(f"infeasible: {res.reason}")
        motion = cell.io.run(res, cell._deadline(res.duration))
        cell.motion_end = cell.io.now()
        if motion is None or not motion.success:
            raise StepFailed(f"stopped: {motion.reason if motion else 'no result'}")
    except (StepFailed, LookupError) as err:
        # let go where the arm stands: the attempt's open step follows any failure
        raise SlipInCarry(f"slipped in the carry ({why}); the way back over the crate {err}", held=True) from err
    width = cell.io.finger_width()
    if width is None or width < cell.s.held_min_width:  # it slid out on the way
        raise SlipInCarry(f"slipped in the carry ({why}): the fruit fell on the way back over the crate", held=False)
    cell.release_world = over
    log.warning("slipped in the carry (%s): carried back over the crate", why)
    raise SlipInCarry(f"slipped in the carry ({why}): put back into the crate", held=True)
