"""End to end through sim.launch: two apples dropped into two corners of the crate (seed 2 of the
`corners` layout), where no view gives a grasp because the hand cannot reach round them below
the rim (thesis 5.1, figure 5.1). With loop.max_nudges at 0 the loop ends with at least one left in
the crate (runs left one or both); with the default it rolls what it cannot grasp out of its
corner with the closed fingers (a PUSH plan) and grasps what it rolled out (a grip held by
friction alone may still drop one on the way to the tray, back into the crate as it happened once)."""

import pytest

pytest.importorskip("rospkg")

from fruitpack.experiments.episode import read_jsonl, run_episode  # noqa: E402

EPISODE_LIMIT_S = 600.0


def test_apples_in_the_crate_corners_are_left_without_nudges_and_placed_with_them(tmp_path):
    without = run_episode(
        "apple", 2, 2, tmp_path / "without", timeout_s=EPISODE_LIMIT_S, layout="corners", extra_args=("max_nudges:=0",)
    )
    assert without["finished"], without
    assert without["stop_reason"] == "no graspable fruit from any view", without
    # (A grasp tried on a corner apple may drop it on the way: the grip holds by friction alone.)
    assert without["left_in_crate"] >= 1, without

    summary = run_episode("apple", 2, 2, tmp_path / "with", timeout_s=EPISODE_LIMIT_S, layout="corners")
    attempts = read_jsonl(tmp_path / "with" / "attempts.jsonl")
    print(summary["stop_reason"], [(a["reason"], a["nudges"]) for a in attempts])
    assert summary["finished"] and summary["placed_in_cells"] >= 1, summary
    # A fruit no view could grasp is grasped after a nudge: in the nudge's cycle, or in a later
    # one when the approach after the nudge stops on contact (the guarded approach) and the next
    # view finds the rolled-out fruit graspable.
    first_nudged = next((i for i, a in enumerate(attempts) if a["nudges"] >= 1), None)
    assert first_nudged is not None, attempts
    assert any(a["held"] for a in attempts[first_nudged:]), attempts
    assert summary["nudges"] >= 1 and summary["nudges"] == sum(a["nudges"] for a in attempts)
