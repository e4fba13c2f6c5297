"""The dynamic_reconfigure .cfg files against the cores they configure: the loop's tunables
(fruitpack.loop.tunables.TUNABLES) and the grasp detector's generator names
(fruitpack.grasping.registry.GENERATORS), the next-best-view policies, gains and
normalisations (fruitpack.nbv) are each the same list in both places."""

import ast

from fruitpack import paths
from fruitpack.grasping.registry import GENERATORS
from fruitpack.loop.tunables import TUNABLES
from fruitpack.nbv.gain import METHODS, NORMALISATIONS
from fruitpack.nbv.policy import POLICIES

SRC = paths.REPO_ROOT / "catkin_ws" / "src"


def calls(cfg, method):
    """The first arguments of every gen.<method>(...) call in a .cfg file."""
    tree = ast.parse((SRC / cfg).read_text())
    return [
        node.args[0].value
        for node in ast.walk(tree)
        if isinstance(node, ast.Call) and getattr(node.func, "attr", "") == method and node.args
    ]


def test_loop_cfg_offers_exactly_the_tunables():
    assert calls("fruitpack_bringup/cfg/Loop.cfg", "add") == list(TUNABLES)


def test_the_grasp_detector_cfg_names_every_registered_generator():
    assert "generator" in calls("fruitpack_grasping/cfg/GraspDetector.cfg", "add")
    assert sorted(calls("fruitpack_grasping/cfg/GraspDetector.cfg", "const")) == sorted(GENERATORS)


def test_the_next_best_view_cfg_offers_every_policy_gain_and_normalisation():
    assert {"policy", "gain", "normalisation"} <= set(calls("fruitpack_perception/cfg/NextBestView.cfg", "add"))
    consts = calls("fruitpack_perception/cfg/NextBestView.cfg", "const")
    assert sorted(consts) == sorted(POLICIES + METHODS + NORMALISATIONS)
