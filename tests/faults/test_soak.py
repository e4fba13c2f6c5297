"""The soak: three scenes back to back (5 apples each), with a node drawn at random killed
every 60 s of sim time (tests/faults/injector.py, plan "soak"; each respawned by roslaunch).
At the end of each scene every fruit is in a cell, in the crate, or recorded as dropped, and
every attempt is in attempts.jsonl once."""

import sys
from pathlib import Path

import pytest

pytest.importorskip("rospkg")

sys.path.insert(0, str(Path(__file__).parent))
from harness import Run  # noqa: E402

SCENES = (0, 1, 2)
COUNT = 5


@pytest.mark.long_fault
@pytest.mark.parametrize("scene", SCENES)
def test_soak_scene_with_a_node_killed_every_minute_accounts_for_every_fruit(tmp_path_factory, scene):
    out = tmp_path_factory.mktemp(f"soak{scene}")
    run = Run("soak", out, count=COUNT, seed=scene, injector_env={"FP_SOAK_SCENE": str(scene)})
    assert not run.report["errors"], run.report["errors"]
    kills = [f for f in run.report["faults"] if f["fault"].startswith("kill")]
    assert kills, "no node was killed"
    assert all(f["end"] is not None for f in kills), kills
    for f in kills:
        assert not run.goals_during(f), (f, run.goals_during(f))
    run.check_accounting()
    print(
        f"scene {scene}: {len(kills)} kills ({', '.join(f['fault'][5:] for f in kills)}), "
        f"{run.summary['placed_in_cells']} in cells, {run.summary['left_in_crate']} in the crate, "
        f"{run.summary['dropped_outside']} dropped outside, {len(run.attempts)} attempt lines"
    )
