"""A held fruit slipping in the carry (issue 32), told from what a Panda cell measures: the
fingers' width (franka_gripper's joint states) and the external force estimate at the hand
(franka_state_controller's F_ext, in world axes here). The gripper reports no force of its own.

Two signs, each held for `hold_s` so that a bump does not count:
- the fingers close past the width they gripped at by `width_drop`: the fruit turns or slides
  out between the pads, and a force-controlled grasp follows it in;
- the load the hand carries (the estimate's downward force, the fruit's weight while it is
  held, over 1 + a/g of the planned vertical acceleration) falls below `load_share` of what it
  carried once lifted: the pads no longer hold the fruit up, it slides down. A fruit lighter than `min_load` is within the estimate's error on a
  Panda (a few N), and only the width tells for it."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

GRAVITY = 9.81  # m/s^2


@dataclass(frozen=True)
class SlipRule:
    width_drop: float = 0.005  # m
    load_share: float = 0.5
    min_load: float = 1.5  # N
    hold_s: float = 0.05  # s on the robot's clock

    def __post_init__(self):
        if not (self.width_drop > 0 and 0 < self.load_share < 1 and self.min_load >= 0 and self.hold_s >= 0):
            raise ValueError(f"slip rule out of range: {self}")


class SlipMonitor:
    """Fed the carry's samples in time order; says once when the fruit slips."""

    def __init__(self, rule: SlipRule, grip_width: float, lifted_load: float):
        """grip_width: m, where the fingers stopped on the fruit; lifted_load: N, the downward
        force the hand carried at rest after the lift."""
        self.rule, self.width0, self.load0 = rule, float(grip_width), float(lifted_load)
        self._since: dict[str, float] = {}
        self._width = self._load = self._last_t = None
        self.slipped: str | None = None

    @property
    def watches_load(self) -> bool:
        return self.load0 >= self.rule.min_load

    def update(
        self, t: float, width: float, force_world: np.ndarray, accel_z: float = 0.0, watch_load: bool = True
    ) -> str | None:
        """The reason the fruit slipped, at the sample where a sign has held for hold_s; None
        before (and after: it is said once). force_world: the external force on the hand (N,
        world axes; a held fruit's weight pulls it down, -z); accel_z: the planned vertical
        acceleration of the hand at t (m/s^2), which the carried load follows: m (g + a).
        watch_load False: the load is no sign now (the fruit is being set down). A load pushing
        the hand up by more than min_load is never one: the fruit rests on something."""
        if self.slipped is not None:
            return None
        # Low-passed over about a third of the hold time: the estimate's noise does not reset a
        # hold, and one bump does not make one.
        k = 1.0 if self._last_t is None else min(1.0, (t - self._last_t) / max(self.rule.hold_s / 3, 1e-9))
        self._last_t = t
        load = -float(np.asarray(force_world, float)[2]) / max(1.0 + accel_z / GRAVITY, 0.1)
        if np.isfinite(width):
            self._width = width if self._width is None else self._width + k * (width - self._width)
        if np.isfinite(load):
            self._load = load if self._load is None else self._load + k * (load - self._load)
        signs = {
            "width": self._width is not None and self._width < self.width0 - self.rule.width_drop,
            "load": watch_load
            and self.watches_load
            and self._load is not None
            and -self.rule.min_load <= self._load < self.rule.load_share * self.load0,
        }
        for name, on in signs.items():
            if not on:
                self._since.pop(name, None)
                continue
            start = self._since.setdefault(name, t)
            if t - start >= self.rule.hold_s:
                if name == "width":
                    self.slipped = f"the fingers closed to {1e3 * self._width:.1f} mm from {1e3 * self.width0:.1f} mm"
                else:
                    self.slipped = f"the hand carries {self._load:.1f} N of the {self.load0:.1f} N it lifted"
                return self.slipped
        return None


class CarryWatch:
    """A SlipMonitor over one dispose, fed what the cell measures while it runs. The width is
    watched from the start; the load once the hand has risen `lift` above where it closed and
    carried for `settle_s` (before, the fruit may still lean on its neighbours or the crate),
    its lifted value the median over that time, and until the hand comes down to `set_down`
    above the release."""

    def __init__(
        self,
        rule: SlipRule,
        grip_width: float,
        grasp_z: float,
        release_z: float = -np.inf,
        lift: float = 0.03,
        settle_s: float = 0.2,
        set_down: float = 0.05,
    ):
        """release_z: the TCP's height where the fruit is let go; from `set_down` above it the load
        is no sign (a fruit set down on the plate or a neighbour early pushes the hand up)."""
        self.monitor = SlipMonitor(rule, grip_width, lifted_load=0.0)
        self.arm_z, self.settle_s = float(grasp_z) + lift, settle_s
        self.disarm_z = float(release_z) + set_down
        self._loads: list[tuple[float, float]] = []
        self.lifted_load: float | None = None

    def update(self, t: float, width: float, force_world: np.ndarray, tcp_z: float) -> str | None:
        """The slip's reason once it is caught (fruitpack.loop.slip.SlipMonitor.update)."""
        force = np.asarray(force_world, float)
        if self.lifted_load is None and tcp_z >= self.arm_z and np.isfinite(force[2]):
            self._loads.append((t, -float(force[2])))
            if t - self._loads[0][0] >= self.settle_s:
                self.lifted_load = float(np.median([f for _, f in self._loads]))
                self.monitor.load0 = self.lifted_load
        return self.monitor.update(t, width, force, watch_load=tcp_z >= self.disarm_z)
