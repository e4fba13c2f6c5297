"""Slip in the carry (fruitpack.loop.slip) on signals shaped as a held apple gives them: a steady
carry with the estimate's noise and the dispose's accelerations is no slip; a fruit sliding
down the pads or turning out of them is, within the hold time, once."""

import numpy as np
import pytest

from fruitpack.loop.slip import SlipMonitor, SlipRule

DT = 0.001  # s: the Panda's 1 kHz state
APPLE_N = 0.2 * 9.81  # a 200 g apple's weight


def carry(seconds, width, load, rng, accel=None):
    """(t, width, force) samples of a carry: load (N) held, noise of 0.3 N and 0.2 mm, the
    dispose's vertical acceleration adding m * a to the load."""
    n = int(seconds / DT)
    t = np.arange(n) * DT
    a = np.zeros(n) if accel is None else accel(t)
    loads = np.broadcast_to(load, (n,)) + 0.2 * a + rng.normal(0.0, 0.3, n)
    widths = np.broadcast_to(width, (n,)) + rng.normal(0.0, 2e-4, n)
    return [(float(t[i]), float(widths[i]), np.array([0.0, 0.0, -loads[i]])) for i in range(n)]


def first_slip(monitor, samples):
    for t, w, f in samples:
        why = monitor.update(t, w, f)
        if why:
            return t, why
    return None, None


def test_a_steady_carry_with_the_disposes_accelerations_is_no_slip():
    rng = np.random.default_rng(0)

    def accel(t):  # up to 6 m/s^2 up and down along the dispose
        return 6.0 * np.sin(2 * np.pi * t / 2.8)

    samples = carry(2.8, 0.072, APPLE_N, rng, accel=accel)
    m = SlipMonitor(SlipRule(), 0.072, APPLE_N)
    assert not any(m.update(t, w, f, accel_z=float(accel(t))) for t, w, f in samples)
    # Without the plan's acceleration the same carry's low load at the bottom of a descent
    # (0.8 N of 2.0) would be taken for a slip: the monitor needs it.
    assert first_slip(SlipMonitor(SlipRule(), 0.072, APPLE_N), samples)[1] is not None


def test_a_fruit_sliding_down_the_pads_is_caught_by_the_load_within_the_hold():
    rng = np.random.default_rng(1)
    held = carry(1.0, 0.072, APPLE_N, rng)
    sliding = [(1.0 + t, w, f * 0.3) for t, w, f in carry(0.5, 0.072, APPLE_N, rng)]  # kinetic friction carries 30 %
    m = SlipMonitor(SlipRule(), 0.072, APPLE_N)
    t, why = first_slip(m, held + sliding)
    # the hold (50 ms) after the low-passed load crosses (a filter lag of some 20 ms)
    assert 1.05 <= t <= 1.08 and "N of the 2.0 N" in why
    assert m.update(2.0, 0.0, np.zeros(3)) is None  # said once


def test_a_fruit_turning_out_of_the_pads_is_caught_by_the_width_and_a_bump_is_not():
    rng = np.random.default_rng(2)
    bump = [(t, w - 0.008 if 0.2 <= t < 0.23 else w, f) for t, w, f in carry(0.5, 0.072, APPLE_N, rng)]
    assert first_slip(SlipMonitor(SlipRule(), 0.072, APPLE_N), bump) == (None, None)  # 30 ms < hold
    closing = [(t, 0.072 - 0.02 * t, f) for t, _, f in carry(1.0, 0.072, APPLE_N, rng)]  # 20 mm/s in
    t, why = first_slip(SlipMonitor(SlipRule(), 0.072, APPLE_N), closing)
    assert 0.30 <= t <= 0.33 and why.startswith("the fingers closed to 66")


def test_a_light_fruit_is_watched_by_its_width_only_and_bad_rules_are_refused():
    rng = np.random.default_rng(3)
    lemon = 0.1 * 9.81  # under min_load: within a Panda's force estimate error
    m = SlipMonitor(SlipRule(), 0.055, lemon)
    assert not m.watches_load
    dropping = [(t, w, f * 0.1) for t, w, f in carry(0.5, 0.055, lemon, rng)]
    assert first_slip(m, dropping) == (None, None)
    with pytest.raises(ValueError, match="out of range"):
        SlipRule(load_share=1.5)


def test_a_carry_watch_takes_the_load_once_lifted_and_a_set_down_is_no_slip():
    """CarryWatch (what a dispose's watch feeds): the lifted load is measured once the hand is
    3 cm up; a fruit set down at the end (the plate pushing the hand up, 8 N, near the release)
    is no slip; the load going while the hand is high is one."""
    from fruitpack.loop.slip import CarryWatch

    def run(slip_at=None):
        w = CarryWatch(SlipRule(), 0.072, grasp_z=0.10, release_z=0.07)
        for k in range(600):  # 3 s at 5 ms: up to 0.30 m, across, down to the release
            t = k * 0.005
            z = 0.10 + min(0.2, 0.4 * t) if t < 2.0 else max(0.07, 0.30 - 0.4 * (t - 2.0))
            load = 0.5 if t < 0.1 else APPLE_N
            if z <= 0.075 and t > 2.0:
                load = -8.0  # set down on the plate: the guarded descent's stop
            if slip_at is not None and t >= slip_at:
                load = 0.1
            why = w.update(t, 0.072, np.array([0.0, 0.0, -load]), z)
            if why:
                return t, why, w
        return None, None, w

    t, why, w = run()
    assert why is None and w.lifted_load == pytest.approx(APPLE_N, abs=0.01)
    t, why, _ = run(slip_at=1.0)
    assert why and "of the 2.0 N it lifted" in why and 1.05 <= t < 1.1
