"""End to end through sim.launch with loop.grading (issue 33): six field apples of development
seed 10, one of them a reject by the sim's truth (a rot spot the inspection finds at any grasp
yaw: eval-grading's views called it reject at -1, 0 and 1 rad). Every fruit the loop holds is
carried to the inspection station and graded through /fruitpack/grade_fruit; the reject ends in
the reject bin and takes no cell; no fruit is left at the station; every fruit is in one place.
(Seed 8's two rejects, bruises, were both measured small and packed: reject recall is issue 33's
open figure, not this test's.)"""

import numpy as np
import pytest

pytest.importorskip("rospkg")

from fruitpack.experiments.episode import read_jsonl, run_episode  # noqa: E402
from fruitpack.workcell import load_workcell  # noqa: E402

EPISODE_LIMIT_S = 1500.0
SEED, COUNT = 10, 6


def test_a_graded_episode_sorts_what_it_holds_and_leaves_nothing_at_the_station(tmp_path):
    s = run_episode(
        "apple", COUNT, SEED, tmp_path, timeout_s=EPISODE_LIMIT_S, extra_args=("grading:=true",), realism="field"
    )
    attempts = read_jsonl(tmp_path / "attempts.jsonl")
    final = read_jsonl(tmp_path / "truth.jsonl")[-1]["fruit"]
    print(s["stop_reason"], s.get("sorting"), [(a["reason"][:60], a.get("inspection")) for a in attempts])
    assert s["finished"], s
    # every fruit in exactly one place, none in the gripper at the end
    places = [f["location"] for f in final]
    assert len(places) == COUNT and "gripper" not in places
    assert sum(f["grade"] == "reject" for f in final) == 1  # the scene's truth
    # nothing left at the station (the hold point's column, on the table or anywhere above it)
    hold = np.asarray(load_workcell()["inspection"]["hold_point"], float)
    at_station = [f for f in final if np.linalg.norm(np.asarray(f["position"][:2]) - hold[:2]) < 0.08]
    assert not at_station, at_station
    # every held fruit that went on was inspected: the grade on its line
    went_on = [a for a in attempts if a["placed"] or a["rejected"]]
    assert went_on and all(a["inspection"] or "not graded" in a["reason"] for a in went_on), went_on
    # what the loop set aside is what lies in the bin, and it took no cell
    rejected = [a for a in attempts if a["rejected"]]
    assert s["in_reject_bin"] == len(rejected) == s["rejected"], (s["in_reject_bin"], len(rejected))
    assert all(a["cell"] is None for a in rejected)
    # the rot-spotted apple is found and set aside; nothing sound is
    assert (s["sorting"]["defect_recall"], s["sorting"]["defect_precision"]) == (1.0, 1.0), s["sorting"]
    assert s["sorting"]["rejects_in_tray"] == 0
    # sound fruit in cells: the inspection saw most of their skin
    seen = [a["inspection"]["coverage"] for a in attempts if a["placed"] and a["inspection"]]
    assert seen and np.median(seen) > 0.6, seen
