"""A tf2 lookup that waits on the wall clock.

tf2_ros's own timeout runs on rospy time. Under /clock, with the sim running many times
faster than the wall clock, a second of sim time can pass before the transform publisher has
had its turn to publish the state at the stamp asked for, and the lookup fails although the
transform comes a moment later. Waiting on the wall clock bounds what the caller loses in
real seconds, whatever the real-time factor."""

from __future__ import annotations

import time


def lookup_transform_wall_clock(buffer, target: str, source: str, stamp, timeout_s: float, poll_s: float = 0.005):
    """`buffer.lookup_transform(target, source, stamp)` once the transform is there or
    `timeout_s` of wall time have passed; the lookup's own exception (its message says what
    was missing) when it never came."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline and not buffer.can_transform(target, source, stamp):
        time.sleep(poll_s)
    return buffer.lookup_transform(target, source, stamp)
