"""The defect detector (unit tier): the ONNX graph computes what the torch network does, and the
shipped model, run by ONNX Runtime, finds a rot spot the station's camera shows, at the sim's
pixels, and the fruit is graded a reject."""

import numpy as np
import pytest

from fruitpack.grading.crops import CROP


def test_the_onnx_export_computes_what_torch_does(tmp_path):
    torch = pytest.importorskip("torch")
    import onnxruntime as ort

    from fruitpack.training.defects import build_net, export_onnx

    torch.manual_seed(0)
    net = build_net()
    net.eval()
    path = tmp_path / "net.onnx"
    export_onnx(net, path)
    x = np.random.default_rng(0).random((3, 4, CROP, CROP)).astype(np.float32)
    with torch.no_grad():
        want = net(torch.from_numpy(x)).numpy()
    got = ort.InferenceSession(str(path), providers=["CPUExecutionProvider"]).run(None, {"crops": x})[0]
    assert got.shape == (3, 5, CROP, CROP)
    assert np.abs(got - want).max() < 1e-4


def test_the_shipped_detector_finds_a_rot_spot_the_station_shows():
    from fruitpack.grading import load_standard
    from fruitpack.grading.detector import MODEL_PATH, DefectDetector, View
    from fruitpack.grading.settings import GradingSettings
    from fruitpack.grading.skin_map import CLASSES
    from fruitpack.robot.transforms import quaternion_to_matrix
    from fruitpack.sim.inspection import fruit_views, top_down_grasp
    from fruitpack.sim.scene import sample_scene
    from fruitpack.sim.world import SimWorld

    if not MODEL_PATH.exists():
        pytest.fail(f"{MODEL_PATH} is not there: `fruitpack train-defects` ships it")
    scene = sample_scene("apple", 3, 12, realism="field")
    world = SimWorld(scene, robot="free_hand")
    world.settle()
    # The spot on the fruit's side that the far camera (+x) sees at the station, yaw 0.
    w, x, y, z = world.fruit_quats()[0]
    R_body_hand = quaternion_to_matrix([x, y, z, w]).T @ top_down_grasp(0.0)
    from fruitpack.sim.inspection import R_STATION

    side = R_body_hand @ R_STATION.T @ np.array([0.8, 0.0, -0.6])
    scene.fruits[0].defects = [{"kind": "rot", "direction": list(side), "diameter": 0.025, "rgb": [0.42, 0.27, 0.12]}]
    world = SimWorld(scene, robot="free_hand")
    world.settle()
    views, radius = fruit_views(world, 0, 0.0)
    detector = DefectDetector(GradingSettings.from_config())
    station = [v for v in views if v.camera == "inspect_far"][0]
    as_view = View(
        station.frame.rgb, station.frame.intrinsics.K, station.frame.camera_pose, station.centre, station.R_world_hand
    )
    classes = detector.classes([as_view], radius)[0]
    rot = CLASSES.index("rot")
    truth = np.where(station.frame.instances == 1, world.skin_labels(station.frame), 0) == rot
    assert truth.sum() > 200
    iou = np.sum((classes == rot) & truth) / np.sum((classes == rot) | truth)
    assert iou > 0.5, iou
    all_views = [View(v.frame.rgb, v.frame.intrinsics.K, v.frame.camera_pose, v.centre, v.R_world_hand) for v in views]
    result = detector.grade(all_views, radius, load_standard("apple"))
    assert result.grade == "reject"
    rots = [d for d in result.defects if d.kind == "rot"]
    assert max(d.diameter for d in rots) == pytest.approx(0.025, rel=0.3)


def test_the_prior_correction_takes_the_boost_and_the_class_weights_off(tmp_path):
    import json

    pytest.importorskip("torch")
    from fruitpack.grading.detector import DefectDetector, training_priors
    from fruitpack.grading.settings import GradingSettings
    from fruitpack.training.defects import build_net, export_onnx

    export_onnx(build_net(), tmp_path / "defect_net.onnx")
    record = {"data": {"boost": 8.0, "pixels_per_class": [50, 45, 3, 1, 1]}, "class_weights": [0.5, 0.5, 1.0, 2.0, 1.0]}
    (tmp_path / "defect_net_training.json").write_text(json.dumps(record))
    d = DefectDetector(GradingSettings(1500, 3, True), tmp_path / "defect_net.onnx")
    want = -np.log([0.5, 0.5, 1.0, 2.0, 1.0]) - np.log(8.0) * np.array([0, 0, 1, 1, 1])
    assert np.allclose(d.logit_offset, want, atol=1e-6)
    # A record from before the weights were kept: the training's rule on its pixel shares.
    del record["class_weights"]
    (tmp_path / "defect_net_training.json").write_text(json.dumps(record))
    boost, w = training_priors(tmp_path / "defect_net.onnx")
    share = np.array([50, 45, 3, 1, 1]) / 100
    assert boost == 8.0 and np.allclose(w, (1 / np.sqrt(share)) / np.mean(1 / np.sqrt(share)))
    off = DefectDetector(GradingSettings(1500, 3, False), tmp_path / "defect_net.onnx")
    assert not off.logit_offset.any()


def test_a_standard_that_allows_a_defect_in_a_grade_but_not_below_is_refused(monkeypatch):
    from fruitpack.grading import standard

    bad = {
        "apple": {
            "grades": ["a", "b", "reject"],
            "limits": {"bruise": {"a": 0.01}},
            "best_side": {"visible_half_angle_deg": 90, "tolerance_deg": 15},
        }
    }
    monkeypatch.setattr(standard, "_load", lambda: bad)
    with pytest.raises(ValueError, match="allowed in every lower one"):
        standard.load_standard("apple")
