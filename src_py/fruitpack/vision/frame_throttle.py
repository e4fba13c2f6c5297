"""Which camera frames a node processes when it needs fewer than the camera sends.

Decided on the frames' stamps (sim or sensor time), not on the node's clock, so the choice is
the same however fast the simulation runs. A stamp earlier than the last one taken (a sim
reset, a bag restarted) starts over. Stamps may jitter by up to STAMP_JITTER_S: a 5 Hz
camera stamped 0.9995 s after a taken frame counts as a second on."""

from __future__ import annotations

STAMP_JITTER_S = 1e-3


class FrameThrottle:
    def __init__(self, max_rate: float):
        """max_rate: frames per second of stamp time at most; 0 takes every frame."""
        if not max_rate >= 0:
            raise ValueError(f"max_rate must be >= 0 (0: every frame), got {max_rate}")
        self.min_period = 1.0 / max_rate if max_rate > 0 else 0.0
        self._last: float | None = None

    def take(self, stamp: float) -> bool:
        """Whether to process the frame stamped `stamp` (s); a taken frame is remembered."""
        if self._last is not None and self._last <= stamp < self._last + self.min_period - STAMP_JITTER_S:
            return False
        self._last = stamp
        return True
