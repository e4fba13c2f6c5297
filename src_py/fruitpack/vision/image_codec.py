"""sensor_msgs/Image payloads <-> NumPy arrays, ROS-free (nodes pass the message's fields).
A malformed image gives None and the reason, so a node can log it and go on."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

CHANNELS = {"rgb8": 3, "bgr8": 3, "mono8": 1, "mono16": 1, "16UC1": 1, "32FC1": 1}
DTYPES = {
    "rgb8": np.uint8,
    "bgr8": np.uint8,
    "mono8": np.uint8,
    "mono16": np.uint16,
    "16UC1": np.uint16,
    "32FC1": np.float32,
}


def decode_image(
    encoding: str, width: int, height: int, step: int, data: bytes, accepted: Sequence[str]
) -> tuple[np.ndarray | None, str]:
    """Colour comes back as RGB (H, W, 3) uint8; 16UC1 depth (mm) as float32 metres."""
    if encoding not in accepted:
        return None, f"encoding '{encoding}' not one of {tuple(accepted)}"
    n = CHANNELS[encoding]
    itemsize = np.dtype(DTYPES[encoding]).itemsize
    if width == 0 or height == 0:
        return None, "image has zero size"
    if step != width * n * itemsize or len(data) < height * step:
        return None, "image size and data do not match"
    arr = np.frombuffer(data, DTYPES[encoding], count=height * width * n)
    arr = arr.reshape(height, width, n) if n > 1 else arr.reshape(height, width)
    if encoding == "bgr8":
        arr = arr[..., ::-1]
    if encoding == "16UC1":
        arr = arr.astype(np.float32) * 0.001
    return np.ascontiguousarray(arr), ""


def encode_fields(array: np.ndarray, encoding: str) -> dict:
    """Keyword fields of a sensor_msgs/Image for `array` (uint8 mono8 / rgb8 / bgr8)."""
    h, w = array.shape[:2]
    n = CHANNELS[encoding]
    return dict(
        height=h,
        width=w,
        encoding=encoding,
        step=w * n * array.dtype.itemsize,
        data=np.ascontiguousarray(array).tobytes(),
    )
