"""The printed targets at true scale: the calibration board and the tray markers, read back by
the same marker detector the calibration and the grid use, each marker side the right number of
pixels for its size at the PNG's dpi, each PDF page the target's size."""

import json

import cv2
import numpy as np
import pytest

from fruitpack.calibration.targets import INCH, print_targets
from fruitpack.vision.markers import detect_markers, make_detector
from fruitpack.workcell import load_workcell


def test_the_board_and_the_tray_markers_print_at_true_scale_and_are_found(tmp_path):
    dpi = 200
    result = print_targets(tmp_path, dpi)
    wc = load_workcell()
    board = result["targets"]["calibration_board"]
    img = cv2.imread(str(tmp_path / board["png"]), cv2.IMREAD_GRAYSCALE)
    found = detect_markers(np.pad(img, 40, constant_values=255), make_detector(board["dictionary"]))
    assert sorted(found) == board["ids"]
    side_px = wc["calibration_board"]["marker_size"] / INCH * dpi
    for corners in found.values():
        assert np.linalg.norm(corners[1] - corners[0]) == pytest.approx(side_px, abs=2.0)
    assert img.shape[1] == pytest.approx(board["width_mm"] / 1000 / INCH * dpi, abs=2)
    ids = {m[2] for m in wc["tray"]["markers"]["cells"]}
    for marker_id in ids:
        t = result["targets"][f"tray_marker_{marker_id}"]
        one = cv2.imread(str(tmp_path / t["png"]), cv2.IMREAD_GRAYSCALE)
        seen = detect_markers(one, make_detector(t["dictionary"]))
        assert list(seen) == [marker_id]
        assert t["width_mm"] == pytest.approx(
            1000 * (wc["tray"]["markers"]["size"] + 2 * wc["tray"]["markers"]["white_margin"])
        )
    # a PDF page of exactly the target's size (points: 1/72 inch)
    pdf = (tmp_path / board["pdf"]).read_bytes().decode("latin-1")
    box = [float(v) for v in pdf.split("/MediaBox [")[1].split("]")[0].split()]
    assert box[2] / 72 * INCH * 1000 == pytest.approx(board["width_mm"], abs=0.5)
    assert json.loads((tmp_path / "targets.json").read_text())["dpi"] == dpi
    with pytest.raises(ValueError):
        print_targets(tmp_path, dpi=10)
