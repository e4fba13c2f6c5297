"""The defect detector's input: a square crop about one fruit's projection (its centre and
radius in world, the camera's intrinsics and pose), resized to CROP pixels, with the projected
disc as a fourth channel (which fruit of the crop is meant); and its output put back into the
full image."""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

CROP = 96  # px: a 7 cm fruit at 0.2-0.6 m covers 55-160 px of a 640 x 480 frame
PAD = 1.3  # the crop's half side over the projected radius


@dataclass(frozen=True)
class CropBox:
    row: int  # top-left, may lie outside the image
    col: int
    side: int  # px, square
    centre_rc: tuple[float, float]  # the projected centre
    radius_px: float


def crop_box(K, T_world_cam, centre, radius: float) -> CropBox | None:
    """The square about the fruit's projection, or None when the camera is within the fruit's
    radius of its centre or behind it."""
    p = T_world_cam[:3, :3].T @ (np.asarray(centre, float) - T_world_cam[:3, 3])
    if p[2] <= radius:
        return None
    K = np.asarray(K, float)
    u = K[0, 0] * p[0] / p[2] + K[0, 2]
    v = K[1, 1] * p[1] / p[2] + K[1, 2]
    r_px = K[0, 0] * radius / np.sqrt(max(p[2] ** 2 - radius**2, 1e-12))
    side = max(8, int(np.ceil(2 * PAD * r_px)))
    return CropBox(int(round(v - side / 2)), int(round(u - side / 2)), side, (float(v), float(u)), float(r_px))


def _overlap(box: CropBox, shape) -> tuple[slice, slice, slice, slice] | None:
    """(image rows, image cols, box rows, box cols) where the box and an image of `shape` meet."""
    h, w = shape[:2]
    r0, c0 = max(box.row, 0), max(box.col, 0)
    r1, c1 = min(box.row + box.side, h), min(box.col + box.side, w)
    if r1 <= r0 or c1 <= c0:
        return None
    return slice(r0, r1), slice(c0, c1), slice(r0 - box.row, r1 - box.row), slice(c0 - box.col, c1 - box.col)


def _window(image: np.ndarray, box: CropBox, fill=0) -> np.ndarray:
    """The box's pixels of the image, padded with `fill` where the box leaves it."""
    out = np.full((box.side, box.side, *image.shape[2:]), fill, dtype=image.dtype)
    meet = _overlap(box, image.shape)
    if meet:
        ir, ic, br, bc = meet
        out[br, bc] = image[ir, ic]
    return out


def detector_input(rgb: np.ndarray, box: CropBox) -> np.ndarray:
    """(4, CROP, CROP) float32: RGB in [0, 1] and the projected disc."""
    img = cv2.resize(_window(rgb, box), (CROP, CROP), interpolation=cv2.INTER_AREA).astype(np.float32) / 255.0
    yy, xx = np.mgrid[0:CROP, 0:CROP] + 0.5
    scale = CROP / box.side
    cy = (box.centre_rc[0] - box.row) * scale
    cx = (box.centre_rc[1] - box.col) * scale
    disc = ((yy - cy) ** 2 + (xx - cx) ** 2 <= (box.radius_px * scale) ** 2).astype(np.float32)
    return np.concatenate([img.transpose(2, 0, 1), disc[None]], axis=0)


def crop_labels(labels: np.ndarray, box: CropBox) -> np.ndarray:
    """(CROP, CROP) int8 of a full-image label map, nearest-neighbour."""
    return cv2.resize(_window(labels, box), (CROP, CROP), interpolation=cv2.INTER_NEAREST)


def paste_classes(classes: np.ndarray, box: CropBox, shape) -> np.ndarray:
    """A (CROP, CROP) class map back into a full image of `shape` (0 outside the box)."""
    out = np.zeros(shape[:2], dtype=np.int8)
    big = cv2.resize(classes.astype(np.uint8), (box.side, box.side), interpolation=cv2.INTER_NEAREST)
    meet = _overlap(box, shape)
    if meet:
        ir, ic, br, bc = meet
        out[ir, ic] = big[br, bc]
    return out
