"""gen-yolo-data: YOLO-seg labels that match the simulation's instance masks."""

import cv2
import numpy as np
import pytest

from fruitpack.datasets.yolo import generate, instance_polygons
from fruitpack.sim.world import SimWorld
from fruitpack.workcell import FRUIT_KINDS


def test_generated_dataset_has_valid_yolo_seg_labels(tmp_path):
    summary = generate(6, 1_000_000, tmp_path)
    assert summary["images"] == 6
    images = sorted((tmp_path / "images").rglob("*.png"))
    labels = sorted((tmp_path / "labels").rglob("*.txt"))
    assert len(images) == len(labels) == 6
    assert (tmp_path / "data.yaml").read_text().count(":") >= 3 + len(FRUIT_KINDS)
    total = 0
    for label in labels:
        for line in label.read_text().splitlines():
            values = line.split()
            assert 0 <= int(values[0]) < len(FRUIT_KINDS)
            coords = np.array(values[1:], dtype=float)
            assert coords.size >= 6 and coords.size % 2 == 0
            assert np.all((coords >= 0) & (coords <= 1))
            total += 1
    assert total == summary["instances"] > 20


def test_label_polygons_cover_their_instance_masks():
    world = SimWorld.build("orange", 12, 1_000_003)
    world.settle()
    frame = world.render("top_view")
    world.close()
    ious = []
    for index, poly in instance_polygons(frame.instances):
        drawn = np.zeros(frame.instances.shape, np.uint8)
        cv2.fillPoly(drawn, [np.round(poly).astype(np.int32)], 1)
        truth = frame.instances == index + 1
        if truth.sum() > 2000:  # well visible fruit
            ious.append((drawn.astype(bool) & truth).sum() / (drawn.astype(bool) | truth).sum())
    assert len(ious) >= 5 and min(ious) > 0.9, ious


def test_an_instance_seen_in_two_pieces_gets_one_polygon_covering_both():
    instances = np.zeros((120, 160), np.int32)
    instances[20:50, 10:60] = 1  # a banana's two ends either side of another fruit
    instances[20:45, 90:150] = 1
    instances[20:50, 65:85] = 2
    polys = dict(instance_polygons(instances))
    drawn = np.zeros(instances.shape, np.uint8)
    cv2.fillPoly(drawn, [np.round(polys[0]).astype(np.int32)], 1)
    truth = instances == 1
    iou = (drawn.astype(bool) & truth).sum() / (drawn.astype(bool) | truth).sum()
    assert iou > 0.9, iou
    assert (drawn.astype(bool) & (instances == 2)).sum() < 0.05 * (instances == 2).sum()  # the bridge is thin


def test_evaluation_seeds_are_refused_for_training_data(tmp_path):
    with pytest.raises(ValueError, match="1000000"):
        generate(2, 3, tmp_path)


def test_training_data_shards_have_their_own_seed_ranges_and_one_data_yaml(tmp_path):
    import yaml

    from fruitpack.training.yolo import SHARD_SEED_STRIDE, generate_shards

    summaries = generate_shards(5, 1_000_000, tmp_path, jobs=2)
    assert [s["images"] for s in summaries] == [3, 2]
    assert summaries[1]["scene_seeds"][0] == 1_000_000 + SHARD_SEED_STRIDE
    assert summaries[0]["scene_seeds"][1] < summaries[1]["scene_seeds"][0]
    data = yaml.safe_load((tmp_path / "data.yaml").read_text())
    assert len(data["train"]) == 2 and len(data["val"]) == 2 and data["names"][4] == "banana"
    assert sum(len(list((tmp_path / f"shard{k}" / "images").rglob("*.png"))) for k in range(2)) == 5
