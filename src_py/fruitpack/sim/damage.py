"""Damage the robot does to fruit, as the sim's truth (SPEC, Additions of 2026-12-20).

- grip force: each finger's normal force on a fruit both fingers squeeze (contacts of the
  fingers' whole bodies whose normal lies along the closing axis; closed fingertips pressing
  on a fruit's top in a nudge are no grip), filtered over FILTER_STEPS; the largest is
  `max_grip_force`.
- impacts: contact episodes of a fruit with anything but the fingers, counted only from the
  moment the fruit left the crate (what the robot causes; the pile's own settling is not).
  An episode starts when its filtered normal force passes IMPACT_MIN_FORCE and ends after
  IMPACT_GAP_STEPS below IMPACT_END_FORCE; it has its peak (filtered) force and its approach
  speed (the largest normal closing speed of its contacts). Each fruit of a fruit-fruit blow
  counts it (both may bruise).
- bruise: an episode whose impact energy, 1/2 m v^2 at the approach speed, reaches the
  kind's bruise threshold (fruit.yaml bruise.drop_height_m onto a hard surface, with its
  source: the energy m g h of the study's drop).

ROS-free; SimRunner (and the damage test's free hand) call update() after every step."""

from __future__ import annotations

from dataclasses import dataclass, field

import mujoco
import numpy as np

from fruitpack.workcell import crate, load_fruit_catalogue

GRAVITY = 9.81
FILTER_STEPS = 3  # 3 ms moving mean: a one-step solver spike is not a blow
IMPACT_MIN_FORCE = 1.0  # N (SPEC): an episode starts above this
IMPACT_END_FORCE = 0.5  # N: and ends after IMPACT_GAP_STEPS below this (a fruit of about 1 N resting
IMPACT_GAP_STEPS = 5  # in its cell is one episode, not one per crossing); a rattle is one blow
GRIP_AXIS_COS = 0.7  # a finger contact grips when its normal is within 45 deg of the closing axis


def bruise_energy(kind: str, mass: float) -> float:
    """J: the impact energy of the kind's bruising drop (fruit.yaml bruise) for this mass."""
    return mass * GRAVITY * float(load_fruit_catalogue()[kind]["bruise"]["drop_height_m"])


@dataclass
class Impact:
    time: float
    other: str  # the body the fruit hit
    peak_force: float  # N, filtered
    speed: float  # m/s, normal approach speed
    energy: float  # J, 1/2 m v^2
    bruise: bool


@dataclass
class FruitDamage:
    kind: str
    mass: float
    bruise_energy: float
    left_crate: bool = False
    max_grip_force: float = 0.0
    impacts: list[Impact] = field(default_factory=list)

    @property
    def bruise_events(self) -> int:
        return sum(i.bruise for i in self.impacts)


class _Episode:
    __slots__ = ("start", "window", "peak", "speed", "quiet")

    def __init__(self, start: float):
        self.start, self.window, self.peak, self.speed, self.quiet = start, [], 0.0, 0.0, 0


class DamageRecorder:
    def __init__(
        self,
        model: mujoco.MjModel,
        geom_to_fruit: np.ndarray,
        fruit_body_ids,
        kinds,
        masses,
        crate_transform: np.ndarray | None = None,
    ):
        """crate_transform: 4x4 from the nominal crate to the true one (SimWorld.crate_transform)."""
        self.model = model
        T = np.eye(4) if crate_transform is None else np.linalg.inv(crate_transform)
        self._to_crate = (T[:3, :3], T[:3, 3])
        self.geom_to_fruit = geom_to_fruit
        self.fruit_body_ids = np.asarray(fruit_body_ids, int)
        fingers = [
            mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, n) for n in ("panda_leftfinger", "panda_rightfinger")
        ]
        self._finger_bodies = fingers
        self.finger_of_geom = np.full(model.ngeom, -1, np.int32)
        for k, b in enumerate(fingers):
            if b >= 0:
                self.finger_of_geom[model.geom_bodyid == b] = k
        self.fruit = [FruitDamage(k, float(m), bruise_energy(k, float(m))) for k, m in zip(kinds, masses)]
        lo, hi = crate().inner_bounds()
        self._crate_lo, self._crate_hi = lo, hi
        self._episodes: dict[tuple[int, int], _Episode] = {}
        self._grip_window = np.zeros((len(self.fruit), 2, FILTER_STEPS))
        self._left = np.zeros(len(self.fruit), bool)  # fruit that left the crate (FruitDamage.left_crate)
        self._step = 0

    # ----------------------------------------------------------------- per step
    def update(self, data: mujoco.MjData):
        self._mark_left_crate(data)
        n = data.ncon
        touched: dict[tuple[int, int], list[float]] = {}  # (fruit, body) -> [force, speed]
        grip = np.zeros((len(self.fruit), 2))
        if n and self.fruit:
            geoms = data.contact.geom[:n]
            fid = self.geom_to_fruit[geoms]
            addr = data.contact.efc_address[:n]
            # Only a fruit's contacts with a finger, or those of a fruit out of the crate, count:
            # picked out in numpy, so the pile's own contacts cost this 1 kHz step no Python loop.
            finger = self.finger_of_geom[geoms]
            counts = (fid >= 0) & ((finger[:, ::-1] >= 0) | self._left[np.maximum(fid, 0)])
            involved = np.nonzero(counts.any(axis=1) & (addr >= 0))[0]
            for k in involved:
                force = abs(float(data.efc_force[addr[k]]))  # elliptic cones: row 0 is the normal
                speed = max(0.0, -float(data.efc_vel[addr[k]]))
                for side in (0, 1):
                    f, other = int(fid[k, side]), int(geoms[k, 1 - side])
                    if f < 0:
                        continue
                    finger = int(self.finger_of_geom[other])
                    if finger >= 0:
                        # the fingers close along their body's y axis (panda_hand's y)
                        axis = data.xmat[self._finger_bodies[finger]].reshape(3, 3)[:, 1]
                        if abs(float(data.contact.frame[k, :3] @ axis)) >= GRIP_AXIS_COS:
                            grip[f, finger] += force
                    elif self.fruit[f].left_crate:
                        entry = touched.setdefault((f, int(self.model.geom_bodyid[other])), [0.0, 0.0])
                        entry[0] += force
                        entry[1] = max(entry[1], speed)
        # A grip is both fingers on the fruit: one finger pressing alone (the hand coming down on
        # a fruit it does not hold) is no grip.
        held = (grip > 0).all(axis=1)
        self._grip_window[:, :, self._step % FILTER_STEPS] = np.where(held[:, None], grip, 0.0)
        filtered = self._grip_window.mean(axis=2).max(axis=1)
        for f, g in enumerate(filtered):
            if g > self.fruit[f].max_grip_force:
                self.fruit[f].max_grip_force = float(g)
        self._update_episodes(touched, float(data.time))
        self._step += 1

    def _mark_left_crate(self, data: mujoco.MjData):
        R, t = self._to_crate
        p = data.xpos[self.fruit_body_ids] @ R.T + t
        inside = np.all((p[:, :2] >= self._crate_lo[:2]) & (p[:, :2] <= self._crate_hi[:2]), axis=1) & (
            p[:, 2] <= self._crate_hi[2] + 0.05
        )
        for f in np.nonzero(~inside & ~self._left)[0]:
            self.fruit[f].left_crate = True
            self._left[f] = True

    def _update_episodes(self, touched: dict[tuple[int, int], list[float]], time: float):
        for key, (force, speed) in touched.items():
            ep = self._episodes.get(key)
            if ep is None:
                ep = self._episodes[key] = _Episode(time)
            ep.window.append(force)
            ep.speed = max(ep.speed, speed)
        for key in list(self._episodes):
            ep = self._episodes[key]
            if key not in touched:
                ep.window.append(0.0)
            del ep.window[:-FILTER_STEPS]
            level = sum(ep.window) / FILTER_STEPS
            if level > IMPACT_MIN_FORCE or (ep.peak > 0.0 and level > IMPACT_END_FORCE):
                ep.peak = max(ep.peak, level)
                ep.quiet = 0
            else:
                ep.quiet += 1
                if ep.peak == 0.0 and key not in touched:
                    del self._episodes[key]  # a touch that never reached the minimum
                elif ep.peak > 0.0 and ep.quiet >= IMPACT_GAP_STEPS:
                    self._close(key, ep)

    def _close(self, key: tuple[int, int], ep: _Episode):
        del self._episodes[key]
        self.fruit[key[0]].impacts.append(self._impact(key, ep))

    def _impact(self, key: tuple[int, int], ep: _Episode) -> Impact:
        f, body = key
        fd = self.fruit[f]
        energy = 0.5 * fd.mass * ep.speed**2
        return Impact(ep.start, self.model.body(body).name, ep.peak, ep.speed, energy, energy >= fd.bruise_energy)

    # ----------------------------------------------------------------- results
    def snapshot(self) -> list[FruitDamage]:
        """Every fruit's damage so far, the episodes still open counted as they stand (a fruit
        resting in its cell is one open episode); the recorder itself is left as it was."""
        out = [
            FruitDamage(d.kind, d.mass, d.bruise_energy, d.left_crate, d.max_grip_force, list(d.impacts))
            for d in self.fruit
        ]
        for key, ep in self._episodes.items():
            if ep.peak > 0.0:
                out[key[0]].impacts.append(self._impact(key, ep))
        return out
