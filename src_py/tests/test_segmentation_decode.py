"""YOLOv8-seg output decoding on constructed tensors: boxes, classes, NMS, masks, letterbox."""

import numpy as np
import pytest

from fruitpack.vision.segmentation import decode, letterbox, nms, to_input_tensor


def constructed_outputs(size=320, nc=5):
    """Two objects: a box at (60..140, 100..180) class 2 and one at (200..280, 40..120)
    class 0, plus a weaker duplicate of the first. Prototype 0 is 'inside the first box',
    prototype 1 'inside the second', so the coefficients pick each object's mask."""
    nm, mh, mw = 32, size // 4, size // 4
    protos = np.full((1, nm, mh, mw), -8.0, np.float32)
    protos[0, 0, 100 // 4 : 180 // 4, 60 // 4 : 140 // 4] = 8.0
    protos[0, 1, 40 // 4 : 120 // 4, 200 // 4 : 280 // 4] = 8.0
    rows = []
    for (x0, y0, x1, y1), c, s, k in (
        ((60, 100, 140, 180), 2, 0.9, 0),
        ((200, 40, 280, 120), 0, 0.8, 1),
        ((62, 102, 142, 182), 2, 0.6, 0),
    ):
        scores = np.zeros(nc)
        scores[c] = s
        coeff = np.zeros(nm)
        coeff[k] = 1.0
        rows.append(np.concatenate([[(x0 + x1) / 2, (y0 + y1) / 2, x1 - x0, y1 - y0], scores, coeff]))
    rows.append(np.concatenate([[10, 10, 5, 5], np.full(nc, 0.01), np.zeros(nm)]))  # below threshold
    return np.array(rows, np.float32).T[None], protos


def test_decoding_gives_boxes_classes_and_masks_in_the_original_image():
    image = np.zeros((240, 320, 3), np.uint8)  # 4:3 like the camera, letterboxed to 320 x 320
    _, lb = letterbox(image, 320)
    assert lb.pad == (0, 40) and lb.scale == pytest.approx(1.0)
    out0, out1 = constructed_outputs()
    out = decode(out0, out1, lb, score_threshold=0.05, iou_threshold=0.4)
    assert [(i.class_id, round(i.score, 2)) for i in out] == [(2, 0.9), (0, 0.8)]  # the duplicate suppressed
    np.testing.assert_allclose(out[0].box, [60, 60, 140, 140], atol=1e-4)  # 40 px of padding removed
    assert out[0].mask.shape == (240, 320)
    truth = np.zeros((240, 320), bool)
    truth[60:140, 60:140] = True
    iou = (out[0].mask & truth).sum() / (out[0].mask | truth).sum()
    assert iou > 0.95
    assert not out[1].mask[60:140, 60:140].any()  # each mask only its own object


def test_letterbox_tensor_and_bad_outputs():
    image = np.random.default_rng(0).integers(0, 255, (480, 640, 3), dtype=np.uint8)
    boxed, lb = letterbox(image, 416)
    assert boxed.shape == (416, 416, 3) and lb.scale == pytest.approx(0.65)
    t = to_input_tensor(boxed)
    assert t.shape == (1, 3, 416, 416) and t.dtype == np.float32 and 0 <= t.min() and t.max() <= 1
    with pytest.raises(ValueError):
        decode(np.zeros((1, 36, 10), np.float32), np.zeros((1, 32, 8, 8), np.float32), lb, 0.05, 0.4)
    assert decode(np.zeros((1, 41, 10), np.float32), np.zeros((1, 32, 8, 8), np.float32), lb, 0.05, 0.4) == []


def test_nms_keeps_the_best_of_overlapping_boxes():
    boxes = np.array([[0, 0, 10, 10], [1, 1, 11, 11], [20, 20, 30, 30]], float)
    assert nms(boxes, np.array([0.5, 0.9, 0.7]), 0.4) == [1, 2]
