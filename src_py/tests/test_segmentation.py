"""Segmentation with the shipped model (ONNX Runtime) on held-out generated images, and the
pieces around it: instance id image, image checks, class mapping, debug drawing."""

import json

import numpy as np
import pytest

from fruitpack import paths
from fruitpack.evaluation.segmentation import evaluate
from fruitpack.vision.image_codec import decode_image, encode_fields
from fruitpack.vision.segmentation import Instance, class_map, draw_instances, instance_image, make_segmenter
from fruitpack.workcell import FRUIT_KINDS

MODEL = paths.MODELS_DIR / "fruit_seg.onnx"


@pytest.fixture(scope="module")
def segmenter():
    return make_segmenter("onnx")


def test_shipped_model_on_60_held_out_images(segmenter, tmp_path):
    """The shipped model on the first 60 of the card's 200 held-out images (seeds below
    1,000,000), against what `fruitpack eval-segmentation --images 60 --seed 0 --out
    models/fruit_seg_eval/first_60` recorded for it (the evaluation is deterministic: same scenes,
    same renders, same model): a guard on what ships, at a third of the 200 images' 2.7 min. The
    issue's goals (mask mAP50 >= 0.9, median IoU >= 0.85, 90 % with IoU >= 0.8) are reported on
    all 200 by `fruitpack eval-segmentation` (models/fruit_seg_eval/eval_segmentation.json)."""
    recorded = json.loads((paths.MODELS_DIR / "fruit_seg_eval" / "first_60" / "eval_segmentation.json").read_text())
    result = evaluate(segmenter, 60, 0, out=tmp_path)
    print(
        {
            k: (round(result[k], 4), round(recorded[k], 4))
            for k in ("mask_map50", "mask_map50_95", "median_iou", "share_visible_iou80")
        }
    )
    assert result["visible_instances"] > 500
    for key in ("mask_map50", "mask_map50_95", "median_iou", "share_visible_iou80"):
        assert result[key] >= recorded[key] - 0.01, key
    assert result["mask_map50"] >= 0.75 and result["median_iou"] >= 0.85
    assert (tmp_path / "iou_histogram.png").stat().st_size > 1000


def test_the_shipped_model_has_the_fruit_classes_and_the_spec_thresholds(segmenter):
    assert segmenter.class_names == list(FRUIT_KINDS)
    assert segmenter.score_threshold == 0.05 and segmenter.iou_threshold == 0.4
    empty = np.full((480, 640, 3), 90, np.uint8)  # a grey image holds no fruit
    assert [i for i in segmenter.segment(empty) if i.score > 0.5] == []


@pytest.mark.parametrize(
    "image, words",
    [
        (np.zeros((0, 0, 3), np.uint8), "zero size"),
        (np.zeros((480, 640), np.uint8), "colour"),
        (np.zeros((480, 640, 3), np.float32), "8-bit"),
        ("not an image", "not an array"),
    ],
)
def test_malformed_images_are_refused_with_a_reason(segmenter, image, words):
    with pytest.raises(ValueError, match=words):
        segmenter.segment(image)


def test_instance_image_gives_the_better_instance_the_overlap():
    a = np.zeros((20, 30), bool)
    a[2:10, 2:12] = True
    b = np.zeros((20, 30), bool)
    b[5:15, 8:20] = True
    ids = instance_image([Instance(0, 0.9, np.zeros(4), a), Instance(1, 0.5, np.zeros(4), b)], (20, 30))
    assert ids.dtype == np.uint8 and ids[6, 9] == 1 and ids[14, 19] == 2 and ids[0, 0] == 0
    assert (ids == 1).sum() == a.sum()
    out = draw_instances(np.zeros((20, 30, 3), np.uint8), [Instance(0, 0.9, np.array([2, 2, 12, 10.0]), a)], ["apple"])
    assert out[5, 5].any() and not out[18, 28].any()


def test_a_coco_model_maps_its_fruit_classes_by_name():
    coco = {0: "person", 46: "banana", 47: "apple", 49: "orange", 50: "broccoli"}
    assert class_map(coco, FRUIT_KINDS) == {46: 4, 47: 0, 49: 1}


def test_image_messages_round_trip_and_bad_ones_have_reasons():
    rgb = np.random.default_rng(1).integers(0, 255, (4, 5, 3), dtype=np.uint8)
    fields = encode_fields(rgb[..., ::-1].copy(), "bgr8")
    back, why = decode_image(
        fields["encoding"], fields["width"], fields["height"], fields["step"], fields["data"], ("rgb8", "bgr8")
    )
    assert why == "" and np.array_equal(back, rgb)
    assert "encoding" in decode_image("mono8", 5, 4, 5, bytes(20), ("rgb8",))[1]
    assert "zero size" in decode_image("rgb8", 0, 0, 0, b"", ("rgb8",))[1]
    assert "do not match" in decode_image("rgb8", 5, 4, 15, bytes(10), ("rgb8",))[1]
    depth, _ = decode_image("16UC1", 2, 1, 4, np.array([1500, 0], np.uint16).tobytes(), ("16UC1",))
    np.testing.assert_allclose(depth, [[1.5, 0.0]], rtol=1e-6)


TRAIN_PYTHON = paths.REPO_ROOT / "build" / "train-venv" / "bin" / "python"

ULTRALYTICS_SIDE = """
import json, sys
import numpy as np
sys.path.insert(0, sys.argv[1])
from fruitpack.vision.segmentation import UltralyticsSegmenter
seg = UltralyticsSegmenter(sys.argv[2], json.loads(sys.argv[3]), 0.05, 0.4, imgsz=int(sys.argv[4]))
image = np.load(sys.argv[5])
np.save(sys.argv[6], np.stack([i.mask for i in seg.segment(image)] or [np.zeros(image.shape[:2], bool)]))
"""


@pytest.mark.skipif(not TRAIN_PYTHON.exists(), reason="needs ultralytics: the training venv (setup/setup-train.sh)")
def test_the_ultralytics_backend_finds_the_same_fruit(segmenter, tmp_path):
    import os
    import subprocess

    from fruitpack.evaluation.segmentation import mask_ious
    from fruitpack.sim.world import SimWorld

    world = SimWorld.build("peach", 10, 33)
    world.settle()
    bgr = np.ascontiguousarray(world.render("top_view").rgb[..., ::-1])
    world.close()
    np.save(tmp_path / "image.npy", bgr)
    env = dict(os.environ, YOLO_OFFLINE="1", YOLO_CONFIG_DIR=str(tmp_path), PYTHONPATH="")
    subprocess.run(
        [
            str(TRAIN_PYTHON),
            "-c",
            ULTRALYTICS_SIDE,
            str(paths.REPO_ROOT / "src_py"),
            str(paths.MODELS_DIR / "fruit_seg.pt"),
            json.dumps(list(FRUIT_KINDS)),
            str(segmenter.input_size),
            str(tmp_path / "image.npy"),
            str(tmp_path / "masks.npy"),
        ],
        check=True,
        env=env,
        cwd=str(tmp_path),
    )
    theirs = list(np.load(tmp_path / "masks.npy"))
    ours = [i.mask for i in segmenter.segment(bgr) if i.score > 0.5]
    ious = mask_ious(ours, theirs).max(axis=1)
    assert len(ours) >= 5 and np.median(ious) > 0.9, ious
