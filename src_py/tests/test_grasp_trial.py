"""The free-floating hand's grasp trial (VGN protocol) on constructed cases, the geometric
baseline end to end on a few scenes, and eval-grasps' bookkeeping."""

import numpy as np
import pytest

from fruitpack.evaluation.grasp_trial import FreeHandTrial
from fruitpack.grasping.candidates import frame_from_axes
from fruitpack.sim.world import SimWorld
from fruitpack.workcell import crate

# Straight down, closing along world x, the camera housing towards world -y (away from the
# crate's near wall): the hand's long side along the crate's long side.
DOWN_ALONG_X = dict(approach=np.array([0.0, 0.0, -1.0]), closing=np.array([-1.0, 0.0, 0.0]))


def test_a_centred_top_grasp_lifts_the_apple(lone_apple):
    world = lone_apple()
    p = world.fruit_positions()[0]
    result = FreeHandTrial(world).run(frame_from_axes(position=p, **DOWN_ALONG_X)[0], 0.08, 0)
    assert result.success, result
    assert result.lifted_mm > 95
    assert 0.06 < result.grasp_width < 0.08  # the apple between the pads


def test_a_grasp_beside_the_apple_closes_on_nothing(lone_apple):
    world = lone_apple()
    p = world.fruit_positions()[0] + [0.0, 0.045, 0.0]  # the pads pass 11 mm beside it
    result = FreeHandTrial(world).run(frame_from_axes(position=p, **DOWN_ALONG_X)[0], 0.08, 0)
    assert not result.success and result.reason == "nothing between the fingers"


def test_a_hand_across_the_crate_hits_its_walls(lone_apple):
    """An apple 5 cm from the -y wall and the 0.204 m hand closing across the wall: its end
    reaches 5 cm into the wall below the rim."""
    lo, hi = crate().inner_bounds()
    world = lone_apple(xy=[(lo[0] + hi[0]) / 2, lo[1] + 0.05])
    p = world.fruit_positions()[0]
    across = frame_from_axes(np.array([0.0, 0.0, -1.0]), np.array([0.0, 1.0, 0.0]), p)[0]
    result = FreeHandTrial(world).run(across, 0.08, 0)
    assert not result.success and "workcell" in result.reason


def test_trials_need_the_free_hand():
    world = SimWorld.build("apple", 1, 0)
    with pytest.raises(ValueError, match="free_hand"):
        FreeHandTrial(world)


def test_geometric_baseline_grasps_apples_with_true_masks():
    from fruitpack.evaluation.grasps import evaluate

    result = evaluate("apple", 5, 100, "geometric", perception="truth")
    assert result["scenes"] == 5 and result["mean_candidates"] > 50
    assert result["success_rate"] >= 0.6, result
    with pytest.raises(ValueError, match="below"):
        evaluate("apple", 5, 999_998, "geometric", perception="truth")


def test_every_generator_on_the_same_scenes_gives_their_paired_difference():
    from fruitpack.evaluation.grasps import evaluate

    result = evaluate("apple", 3, 110, "all", perception="truth")
    runs = result["generators"]
    assert set(runs) == {"geometric", "network"} and all(r["scenes"] == 3 for r in runs.values())
    d = result["paired"]["network_minus_geometric_success"]
    assert d == pytest.approx(runs["network"]["success_rate"] - runs["geometric"]["success_rate"])
    low, high = result["paired"]["network_minus_geometric_success_ci95"]
    assert low <= d <= high and -1.0 <= d <= 1.0
