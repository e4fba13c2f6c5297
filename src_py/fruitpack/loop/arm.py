"""The arm's state as the loop's cell reads it through a CellIO: a pose once the arm is at rest
on TF, and the recovery from a collision reflex."""

from __future__ import annotations

import logging
import time

import numpy as np

from fruitpack.loop.errors import StepFailed
from fruitpack.loop.io import CellIO
from fruitpack.loop.settings import pose_offset

log = logging.getLogger("fruitpack.loop")

TCP_FRAME = "panda_hand_tcp"
REFLEX_LEAVE_S = 2.0  # s (wall) the robot has to leave REFLEX after error_recovery finished
# Two successive hand poses on TF this close: the arm is at rest. TF's latest transform can trail
# the arm under load, so a pose is read only once it stops changing.
SETTLED_M, SETTLED_DEG, SETTLE_TIMEOUT_S = 5e-4, 0.1, 2.0


def settled_pose(io: CellIO, frame: str, timeout_s: float = SETTLE_TIMEOUT_S) -> np.ndarray:
    """frame in world once two successive transforms on TF agree (the arm at rest); after
    timeout_s of wall time, the latest. LookupError when TF has none."""
    deadline = time.monotonic() + timeout_s
    last_T, last_stamp = None, None
    while True:
        T, stamp = io.hand_pose(frame)
        if last_stamp is None or stamp > last_stamp:  # a newer transform
            if last_stamp is not None:
                metres, degrees = pose_offset(last_T, T)
                if metres < SETTLED_M and degrees < SETTLED_DEG:
                    return T
            last_T, last_stamp = T, stamp
        if time.monotonic() > deadline:
            log.warning("%s still moving on TF after %.1f s; using its latest pose", frame, timeout_s)
            return T
        time.sleep(0.005)


def recover_from_reflex(io: CellIO, timeout_s: float) -> None:
    """error_recovery, then wait (wall clock) for the robot to leave REFLEX."""
    if not io.error_recovery(timeout_s):
        raise StepFailed("error recovery did not finish")
    deadline = time.monotonic() + REFLEX_LEAVE_S
    while io.reflex.in_reflex and time.monotonic() < deadline:
        time.sleep(0.01)
    if io.reflex.in_reflex:
        raise StepFailed("the robot is still in REFLEX after error recovery")
    log.info("recovered from the collision reflex")
