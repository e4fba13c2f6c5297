"""The grading node's core (fruitpack.grading.held, unit tier, MuJoCo and ONNX Runtime): a held
fruit's views built from the frames the loop sends (the crate frame, one station trigger, the
grasp and hold poses) grade it as the evaluation's own views do, and a request that cannot be
graded is refused with its reason."""

import numpy as np
import pytest

from fruitpack.grading import load_standard
from fruitpack.grading.detector import DefectDetector, View
from fruitpack.grading.held import CameraFrame, held_fruit_views
from fruitpack.grading.settings import GradingSettings
from fruitpack.sim.inspection import R_STATION, fruit_views, top_down_grasp
from fruitpack.sim.scene import sample_scene
from fruitpack.sim.world import SimWorld
from fruitpack.workcell import load_workcell


@pytest.fixture(scope="module")
def held():
    """A field apple with a 24 mm rot spot on its side, seen as the loop would see it."""
    scene = sample_scene("apple", 6, 77, realism="field")
    scene.fruits[0].defects = [
        {"kind": "rot", "direction": [1.0, 0.0, 0.0], "diameter": 0.024, "rgb": [0.42, 0.27, 0.12]}
    ]
    world = SimWorld(scene, robot="free_hand")
    world.settle()
    found, radius = fruit_views(world, 0, 0.4)
    world.close()
    return found, radius


def _frames(found):
    return [CameraFrame(v.frame.rgb, v.frame.intrinsics.K, v.frame.camera_pose) for v in found]


def _pose(R, p):
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = R, p
    return T


def test_views_from_the_loops_frames_grade_as_the_evaluations(held):
    found, radius = held
    assert found[0].camera == "top_view"  # the crate view came
    frames = _frames(found)
    hold_point = np.asarray(load_workcell()["inspection"]["hold_point"], float)
    T_grasp = _pose(top_down_grasp(0.4), found[0].centre)
    views, why = held_fruit_views(frames[0], found[0].centre, T_grasp, frames[1:], _pose(R_STATION, hold_point), radius)
    assert why == "" and len(views) == len(found)
    reference = [View(v.frame.rgb, v.frame.intrinsics.K, v.frame.camera_pose, v.centre, v.R_world_hand) for v in found]
    detector = DefectDetector(GradingSettings.from_config())
    standard = load_standard("apple")
    a, b = detector.grade(views, radius, standard), detector.grade(reference, radius, standard)
    assert a.grade == b.grade == "reject"  # any rot rejects, and this one is seen
    assert a.coverage == pytest.approx(b.coverage) and a.coverage > 0.7
    assert np.allclose(a.best_side, b.best_side)
    # without the crate view less of the skin is seen (the top)
    views, _ = held_fruit_views(None, None, T_grasp, frames[1:], _pose(R_STATION, hold_point), radius)
    assert detector.grade(views, radius, standard).coverage < a.coverage - 0.1


@pytest.mark.parametrize(
    "change, reason",
    [
        (dict(radius=0.0), "no held fruit's"),
        (dict(radius=float("nan")), "no held fruit's"),
        (dict(station=[]), "no inspection camera frame"),
        (dict(T_hold=np.zeros((4, 4))), "the hold pose has no rotation"),
        (dict(T_grasp=np.full((4, 4), np.nan)), "the grasp pose is not a finite pose"),
        (dict(crate_centre=[np.nan, 0.0, 0.0]), "fruit centre is not a finite point"),
        (dict(bad_K=True), "camera_info K is not a camera's"),
        (dict(grey=True), "not a colour image"),
    ],
)
def test_a_request_that_cannot_be_graded_is_refused_with_its_reason(held, change, reason):
    found, radius = held
    frames = _frames(found)
    hold_point = np.asarray(load_workcell()["inspection"]["hold_point"], float)
    args = dict(
        crate=frames[0],
        crate_centre=found[0].centre,
        T_grasp=_pose(top_down_grasp(0.4), found[0].centre),
        station=frames[1:],
        T_hold=_pose(R_STATION, hold_point),
        radius=radius,
    )
    if change.pop("bad_K", False):
        args["station"] = [CameraFrame(frames[1].rgb, np.zeros((3, 3)), frames[1].T_world_cam)]
    if change.pop("grey", False):
        args["crate"] = CameraFrame(frames[0].rgb[..., 0], frames[0].K, frames[0].T_world_cam)
    args.update(change)
    views, why = held_fruit_views(**args)
    assert views is None and reason in why
