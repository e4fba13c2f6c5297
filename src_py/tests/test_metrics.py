"""The loop's summary counts every attempt, sorts each into one outcome, and gives every rate
its Wilson interval."""

import pytest

from fruitpack.loop.metrics import FAILURES, outcome, summarise, with_truth


def line(placed=False, closed=True, held=True, dropped=False, reason="", **extra):
    return {
        "placed": placed,
        "closed": closed,
        "held": held,
        "dropped": dropped,
        "reason": reason or ("placed" if placed else ""),
        "candidates_tried": 1,
        "planner_calls": 1,
        "planner_reached": 1,
        "views_used": 1,
        "sim_time_s": 10.0,
        "wall_s": 12.0,
        **extra,
    }


# Eight attempts as the table logs them: 5 placed, 1 blocked approach, 1 empty close, 1 drop.
LINES = (
    [line(placed=True) for _ in range(5)]
    + [line(closed=False, held=False, reason="execute_grasp: approach blocked 14 mm from the grasp")]
    + [line(held=False, reason="nothing held after closing")]
    + [line(dropped=True, reason="dropped during disposal")]
)


def test_outcomes_add_up_to_the_attempts():
    m = summarise(LINES, 10)
    assert m["attempts"] == 8 and m["trials"] == 7 and m["placed"] == 5
    assert m["failures"]["blocked"] == 1 and m["failures"]["empty_close"] == 1 and m["failures"]["dropped"] == 1
    assert set(FAILURES) <= set(m["failures"]) and m["reflexes"] == 0
    assert sum(m["failures"].values()) + m["placed"] == m["attempts"]
    assert m["success_per_attempt"] == pytest.approx(5 / 8) and m["success_rate"] == pytest.approx(5 / 7)


def test_every_rate_has_a_wilson_interval_around_it():
    m = summarise(LINES, 10)
    for key in ("success_rate", "success_per_attempt", "clearance", "grasp_feasibility", "grasp_plan_acceptance"):
        low, high = m[f"{key}_ci95"]
        assert low <= m[key] <= high and high - low > 0.05, key  # 8 attempts: a wide interval
    assert summarise([], 3)["success_rate_ci95"] is None  # no trial, no interval


def test_the_sims_truth_decides_what_was_placed():
    m = with_truth(summarise(LINES, 10), placed_in_cells=4)  # one 'placed' fruit rolled out of its cell
    assert m["failures"]["missed_cell"] == 1 and m["success_per_attempt"] == pytest.approx(4 / 8)
    assert m["clearance"] == pytest.approx(0.4) and sum(m["failures"].values()) + 4 == m["attempts"]


def test_a_reflex_is_its_own_failure():
    a = line(held=False, closed=False, reason="execute_grasp: collision reflex (joint 2, 24.1 Nm)")
    assert outcome(a) == "reflex" and summarise([a], 1)["reflexes"] == 1
    assert outcome(line(failure="reflex")) == "reflex"  # the loop's own label wins


def test_throughput_counts_placed_fruit_per_robot_minute_and_the_arms_idle_time():
    """8 attempts of 10 s of robot time, 5 placed: 5 in 80 s, 3.75 a minute. Of each attempt's
    10 s, 2 s waiting on segmentation and planning: idle 0.2. frame_to_grasp: the median."""
    states = {"go_to_view": 2.0, "segment": 1.0, "plan_grasp": 1.0, "execute_grasp": 3.0, "execute_dispose": 3.0}
    lines = [
        {**a, "state_sim_s": states, "frame_to_grasp_ms": ms}
        for a, ms in zip(LINES, [200, 250, 300, 350, 400, 450, 500, 550])
    ]
    m = summarise(lines, 10)
    assert m["placed_per_minute"] == pytest.approx(60 * 5 / 80)
    low, high = m["placed_per_minute_ci95"]
    assert low < m["placed_per_minute"] < high and high - low > 0.5  # 8 attempts: a wide interval
    assert m["idle_share"] == pytest.approx(0.2)
    assert m["frame_to_grasp_ms"] == pytest.approx(375.0)
    # counted with the sim's truth: 4 of the 5 in cells
    t = with_truth(summarise(lines, 10), placed_in_cells=4, lines=lines)
    assert t["placed_per_minute"] == pytest.approx(60 * 4 / 80)
    assert summarise([], 3)["placed_per_minute"] is None
