"""The segmenter's work region: the crate or the tray projected from the workcell geometry,
and segmentation inside a region giving masks and boxes in the whole image's pixels."""

import numpy as np
import pytest

from fruitpack.sim.camera import CameraIntrinsics
from fruitpack.vision.roi import check_region, crate_box, project_box, tray_box, work_region
from fruitpack.vision.segmentation import Instance, Segmenter
from fruitpack.workcell import load_workcell, view_pose

CAM = load_workcell()["camera"]
K = CameraIntrinsics.from_fovy(CAM["width"], CAM["height"], CAM["fovy_deg"]).K
W, H = CAM["width"], CAM["height"]


def _project(T, p):
    pc = np.linalg.inv(T) @ np.append(p, 1.0)
    return (K @ pc[:3])[:2] / pc[2]


@pytest.mark.parametrize("view, box, most", [("top", crate_box, 0.5), ("tray", tray_box, 0.9)])
def test_the_named_view_gets_its_own_box_and_every_corner_lies_inside(view, box, most):
    T = view_pose(view)
    region = work_region(T, K, W, H)
    assert region == project_box(*box(), T, K, W, H)[0]
    x0, y0, x1, y1 = region
    lo, hi = box()
    for x in (lo[0], hi[0]):
        for y in (lo[1], hi[1]):
            for z in (lo[2], hi[2]):
                u, v = _project(T, np.array([x, y, z]))
                assert x0 <= u < x1 or (u < 0 and x0 == 0) or (u >= W and x1 == W)
                assert y0 <= v < y1 or (v < 0 and y0 == 0) or (v >= H and y1 == H)
    # The point of the crop: a smaller part of the frame than the whole image.
    print(view, region, (x1 - x0) * (y1 - y0) / (W * H))
    assert (x1 - x0) * (y1 - y0) < most * W * H


def test_a_camera_looking_away_from_both_boxes_segments_the_whole_image():
    T = view_pose("top")
    T[:3, 3] += [0.0, 0.0, -2.0]  # below the table, looking down: both boxes behind it
    assert work_region(T, K, W, H) is None


class _FixedSegmenter(Segmenter):
    """Reports one square instance at a fixed place of whatever image it is given."""

    class_names = ["apple"]

    def __init__(self):
        super().__init__(0.05, 0.4)
        self.seen_shape = None

    def _segment(self, bgr):
        self.seen_shape = bgr.shape
        mask = np.zeros(bgr.shape[:2], bool)
        mask[10:20, 5:15] = True
        return [Instance(0, 0.9, np.array([5.0, 10.0, 15.0, 20.0]), mask)]


def test_a_region_is_segmented_alone_and_mapped_back_to_whole_image_pixels():
    seg = _FixedSegmenter()
    found = seg.segment(np.zeros((H, W, 3), np.uint8), (100, 50, 300, 250))
    assert seg.seen_shape == (200, 200, 3)
    inst = found[0]
    assert inst.mask.shape == (H, W) and inst.mask.sum() == 100
    ys, xs = np.nonzero(inst.mask)
    assert (xs.min(), ys.min(), xs.max(), ys.max()) == (105, 60, 114, 69)
    np.testing.assert_allclose(inst.box, [105, 60, 115, 70])


@pytest.mark.parametrize(
    "region, words",
    [
        ((0, 0, 1, 1), "leaves nothing"),
        ((0, 0, np.nan, 5), "finite"),
        ((1, 2, 3), "4 finite"),
        ((700, 0, 800, 100), "leaves nothing"),
    ],
)
def test_bad_regions_are_refused_with_a_reason(region, words):
    with pytest.raises(ValueError, match=words):
        check_region(region, W, H)
