"""`fruitpack print-targets`: the cell's printed targets at true scale, from workcell.yaml (the
same values the calibration and the grid detector use): the hand-eye calibration board
(calibration_board: its ArUco grid and margin) and the tray's markers (tray.markers: each black
square with its white margin, one per marked cell). Each target is a PDF whose page is the
target's size (print it at 100 %, no fit-to-page) and a PNG at `dpi`, with a JSON of the
dimensions to check the print against with a ruler."""

from __future__ import annotations

import json
from pathlib import Path

import cv2
import numpy as np

from fruitpack.calibration.board import CalibrationBoard
from fruitpack.workcell import load_workcell

INCH = 0.0254  # m


def tray_marker_image(marker_id: int, size: float, margin: float, dictionary: str, dpi: int) -> np.ndarray:
    """One tray marker with its white margin (grey uint8), `dpi` pixels an inch."""
    ppm = dpi / INCH
    side, border = int(round(size * ppm)), int(round(margin * ppm))
    dic = cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, dictionary))
    img = np.full((side + 2 * border, side + 2 * border), 255, np.uint8)
    img[border : border + side, border : border + side] = cv2.aruco.generateImageMarker(dic, marker_id, side)
    return img


def _write(out: Path, name: str, img: np.ndarray, size_m: np.ndarray, dpi: int) -> dict:
    """name.png (dpi) and name.pdf (a page of exactly size_m)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    cv2.imwrite(str(out / f"{name}.png"), img)
    w_in, h_in = (float(v) / INCH for v in size_m)
    fig = plt.figure(figsize=(w_in, h_in), dpi=dpi)
    ax = fig.add_axes((0, 0, 1, 1))
    ax.imshow(img, cmap="gray", vmin=0, vmax=255, interpolation="nearest")
    ax.set_axis_off()
    fig.savefig(out / f"{name}.pdf", dpi=dpi)
    plt.close(fig)
    return {
        "png": f"{name}.png",
        "pdf": f"{name}.pdf",
        "width_mm": 1000 * float(size_m[0]),
        "height_mm": 1000 * float(size_m[1]),
    }


def print_targets(out: Path, dpi: int = 300, workcell: dict | None = None) -> dict:
    if dpi < 72:
        raise ValueError("dpi must be at least 72 (a marker needs a few pixels per bit)")
    wc = workcell or load_workcell()
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    board = CalibrationBoard.from_config(wc["calibration_board"])
    per_marker = int(round(board.marker_size / INCH * dpi))
    targets = {
        "calibration_board": {
            **_write(out, "calibration_board", board.image(per_marker), board.size, dpi),
            "marker_size_mm": 1000 * board.marker_size,
            "separation_mm": 1000 * board.separation,
            "margin_mm": 1000 * board.margin,
            "ids": list(board.ids),
            "dictionary": board.dictionary,
            "place": f"flat on the table, its centre at x {board.center_xy[0]:.3f}, y {board.center_xy[1]:.3f} m in "
            "world, its axes along world's, the first id at its -x, +y corner",
        }
    }
    m = wc["tray"]["markers"]
    for row, col, marker_id in m["cells"]:
        img = tray_marker_image(int(marker_id), float(m["size"]), float(m["white_margin"]), m["dictionary"], dpi)
        side = float(m["size"]) + 2 * float(m["white_margin"])
        targets[f"tray_marker_{marker_id}"] = {
            **_write(out, f"tray_marker_{marker_id}", img, np.array([side, side]), dpi),
            "marker_size_mm": 1000 * float(m["size"]),
            "margin_mm": 1000 * float(m["white_margin"]),
            "id": int(marker_id),
            "dictionary": m["dictionary"],
            "place": f"centred in tray cell row {row}, column {col}",
        }
    summary = {"dpi": dpi, "targets": targets}
    (out / "targets.json").write_text(json.dumps(summary, indent=1) + "\n")
    return summary
