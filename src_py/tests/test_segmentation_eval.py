"""eval-segmentation's metrics on constructed masks, and the visibility it measures in the sim."""

import numpy as np
import pytest

from fruitpack.evaluation.segmentation import ImageRecord, TruthInstance, mask_ious, summarise
from fruitpack.sim.world import SimWorld
from fruitpack.vision.segmentation import Instance


def disc(cx, cy, r, shape=(120, 160)):
    yy, xx = np.mgrid[: shape[0], : shape[1]]
    return (xx - cx) ** 2 + (yy - cy) ** 2 <= r**2


def record(truth, predictions, ignored=()):
    pm = [p.mask for p in predictions]
    return ImageRecord(
        list(truth),
        list(ignored),
        list(predictions),
        mask_ious(pm, [t.mask for t in truth]),
        mask_ious(pm, list(ignored)),
    )


def pred(class_id, score, mask):
    ys, xs = np.nonzero(mask)
    return Instance(class_id, score, np.array([xs.min(), ys.min(), xs.max() + 1, ys.max() + 1], float), mask)


def test_perfect_predictions_score_one():
    a, b = disc(40, 40, 15), disc(110, 70, 20)
    r = record([TruthInstance(0, a, 1.0), TruthInstance(1, b, 0.9)], [pred(0, 0.9, a), pred(1, 0.8, b)])
    s, ious = summarise([r], 5)
    assert s["mask_map50"] == pytest.approx(1.0) and s["mask_map50_95"] == pytest.approx(1.0)
    assert s["median_iou"] == pytest.approx(1.0) and s["share_visible_iou80"] == 1.0


def test_a_shifted_mask_fails_the_strict_thresholds_and_a_wrong_class_is_a_false_positive():
    a = disc(60, 60, 20)
    shifted = disc(66, 60, 20)  # IoU about 0.62
    iou = (a & shifted).sum() / (a | shifted).sum()
    r = record([TruthInstance(0, a, 1.0)], [pred(0, 0.9, shifted), pred(2, 0.95, a)])
    s, ious = summarise([r], 5)
    assert s["mask_map50"] == pytest.approx(1.0)  # class 0 found at IoU 0.5; class 2 has no truth
    n_passed = int(np.sum(np.round(np.arange(0.5, 0.951, 0.05), 2) <= iou))
    assert s["mask_map50_95"] == pytest.approx(n_passed / 10)
    assert s["median_iou"] == pytest.approx(1.0)  # the wrong-class mask still outlines it: IoU is class-free
    # The same truth with only the shifted mask: its IoU is what the figures report.
    s2, _ = summarise([record([TruthInstance(0, a, 1.0)], [pred(0, 0.9, shifted)])], 5)
    assert s2["median_iou"] == pytest.approx(iou) and s2["share_visible_iou80"] == 0.0


def test_false_positives_above_the_true_one_lower_precision_but_slivers_are_ignored():
    a = disc(40, 40, 15)
    sliver = disc(140, 100, 3)
    empty = disc(100, 30, 10)
    r = record(
        [TruthInstance(0, a, 1.0)], [pred(0, 0.9, empty), pred(0, 0.8, a), pred(0, 0.7, sliver)], ignored=[sliver]
    )
    s, _ = summarise([r], 5)
    # Ranked: FP, TP -> precision 0.5 at recall 1; the sliver's detection is not counted.
    assert s["mask_map50"] == pytest.approx(0.5, abs=0.01)


def test_missed_fruit_and_partly_visible_fruit():
    a, b = disc(40, 40, 15), disc(110, 70, 20)
    r = record([TruthInstance(0, a, 1.0), TruthInstance(0, b, 0.5)], [pred(0, 0.9, a)])
    s, ious = summarise([r], 5)
    assert s["mask_map50"] == pytest.approx(0.5, abs=0.01)  # recall stops at one half
    assert s["visible_instances"] == 1  # b is only half visible: not in the IoU figures


def test_silhouettes_measure_how_much_of_each_fruit_is_visible():
    world = SimWorld.build("apple", 12, 7)
    world.settle()
    frame = world.render("top_view")
    areas = world.silhouette_areas("top_view")
    world.close()
    visible = np.bincount(frame.instances.ravel(), minlength=13)[1:]
    assert np.all(visible <= areas + 2)  # never more seen than the whole silhouette
    share = visible[areas > 0] / areas[areas > 0]
    assert share.max() > 0.97  # some apples lie on top, in full view
    assert share.min() < 0.7  # and some lie below others or behind the crate wall
