"""sensor_msgs/PointCloud2 payloads -> NumPy, ROS-free (nodes pass the message's fields).
Reading x, y, z straight from the buffer is two orders of magnitude faster than
point_cloud2.read_points' per-point tuples, which cost a grasp request about 0.1 s per 10k points."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

# sensor_msgs/PointField datatypes
FLOAT32, FLOAT64 = 7, 8
_DTYPES = {FLOAT32: "f4", FLOAT64: "f8"}


def decode_xyz(
    fields: Sequence[tuple[str, int, int, int]],
    point_step: int,
    width: int,
    height: int,
    data: bytes,
    is_bigendian: bool = False,
    skip_nans: bool = False,
) -> tuple[np.ndarray | None, str]:
    """(N, 3) float64 points from the x, y, z fields; `fields` are (name, offset, datatype,
    count) as in PointField. A malformed cloud gives None and the reason."""
    n = int(width) * int(height)
    by_name = {f[0]: f for f in fields}
    if n and not {"x", "y", "z"} <= set(by_name):
        return None, "the cloud has no x, y, z fields"
    if n == 0:
        return np.zeros((0, 3)), ""
    order = ">" if is_bigendian else "<"
    columns = []
    for axis in ("x", "y", "z"):
        _, offset, datatype, _ = by_name[axis]
        if datatype not in _DTYPES:
            return None, f"field {axis} has datatype {datatype}; only float32 and float64 are read"
        size = np.dtype(_DTYPES[datatype]).itemsize
        if offset < 0 or offset + size > point_step:
            return None, f"field {axis} lies outside the point step {point_step}"
        columns.append((axis, order + _DTYPES[datatype], offset))
    if point_step < 1 or len(data) < n * point_step:
        return None, f"data holds {len(data)} bytes, {n} points of {point_step} need {n * point_step}"
    dtype = np.dtype(
        {
            "names": [c[0] for c in columns],
            "formats": [c[1] for c in columns],
            "offsets": [c[2] for c in columns],
            "itemsize": point_step,
        }
    )
    rec = np.frombuffer(data, dtype, count=n)
    points = np.column_stack([rec["x"], rec["y"], rec["z"]]).astype(float)
    if skip_nans:
        points = points[np.all(np.isfinite(points), axis=1)]
    return points, ""


def xyz_from_cloud(msg, skip_nans: bool = False) -> tuple[np.ndarray | None, str]:
    """decode_xyz of a PointCloud2 message (anything with its attributes)."""
    fields = [(f.name, f.offset, f.datatype, f.count) for f in msg.fields]
    return decode_xyz(fields, msg.point_step, msg.width, msg.height, msg.data, msg.is_bigendian, skip_nans)


def encode_xyz32(points: np.ndarray, point_field) -> dict:
    """Keyword fields of an unorganised float32 x, y, z PointCloud2 for `points` (N, 3);
    `point_field` is the PointField message class (kept out of this module's imports)."""
    xyz = np.ascontiguousarray(np.asarray(points, dtype="<f4").reshape(-1, 3))
    fields = [point_field(name=name, offset=4 * k, datatype=FLOAT32, count=1) for k, name in enumerate("xyz")]
    return dict(
        height=1,
        width=len(xyz),
        fields=fields,
        is_bigendian=False,
        point_step=12,
        row_step=12 * len(xyz),
        data=xyz.tobytes(),
        is_dense=bool(np.isfinite(xyz).all()),
    )


UINT8 = 2


def decode_labels(
    fields: Sequence[tuple[str, int, int, int]], point_step: int, width: int, height: int, data: bytes
) -> tuple[np.ndarray | None, str]:
    """(N,) uint8 of a cloud's `label` field (cloud_fusion's: 1 = the target), or None and why
    (no such field is not an error: the reason is empty)."""
    by_name = {f[0]: f for f in fields}
    if "label" not in by_name:
        return None, ""
    _, offset, datatype, _ = by_name["label"]
    n = int(width) * int(height)
    if datatype != UINT8:
        return None, f"field label has datatype {datatype}, not uint8"
    if offset < 0 or offset + 1 > point_step or len(data) < n * point_step:
        return None, "field label lies outside the points' data"
    return np.frombuffer(data, np.uint8, count=n * point_step).reshape(n, point_step)[:, offset].copy(), ""


def labels_from_cloud(msg) -> tuple[np.ndarray | None, str]:
    """decode_labels of a PointCloud2 message."""
    fields = [(f.name, f.offset, f.datatype, f.count) for f in msg.fields]
    return decode_labels(fields, msg.point_step, msg.width, msg.height, msg.data)
