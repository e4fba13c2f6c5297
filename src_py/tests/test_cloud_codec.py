"""PointCloud2 decoding and encoding against sensor_msgs' own point_cloud2 module."""

import numpy as np
import pytest

point_cloud2 = pytest.importorskip("sensor_msgs.point_cloud2")
from sensor_msgs.msg import PointCloud2, PointField  # noqa: E402
from std_msgs.msg import Header  # noqa: E402

from fruitpack.vision.cloud_codec import decode_xyz, encode_xyz32, xyz_from_cloud  # noqa: E402


def _points(n=500, seed=0):
    return np.random.default_rng(seed).uniform(-1, 1, size=(n, 3))


def test_round_trip_matches_point_cloud2():
    pts = _points()
    ours = PointCloud2(header=Header(frame_id="camera"), **encode_xyz32(pts, PointField))
    theirs = point_cloud2.create_cloud_xyz32(Header(frame_id="camera"), pts.astype(np.float32))
    assert ours.data == theirs.data and ours.point_step == theirs.point_step
    back, why = xyz_from_cloud(theirs)
    assert why == ""
    np.testing.assert_array_equal(back, np.array(list(point_cloud2.read_points(theirs, ("x", "y", "z")))))
    np.testing.assert_array_equal(back, pts.astype(np.float32))


def test_reads_xyz_among_other_fields_and_float64():
    pts = _points(50, 1)
    fields = [
        PointField("rgb", 0, PointField.FLOAT32, 1),
        PointField("z", 4, PointField.FLOAT64, 1),
        PointField("x", 12, PointField.FLOAT32, 1),
        PointField("y", 16, PointField.FLOAT32, 1),
    ]
    rows = [(0.5, z, x, y) for x, y, z in pts]
    cloud = point_cloud2.create_cloud(Header(), fields, rows)
    back, why = xyz_from_cloud(cloud)
    assert why == ""
    # (read_points would give these in the fields' offset order: z, x, y)
    np.testing.assert_allclose(back, pts, atol=1e-6)


def test_nans_kept_or_skipped():
    pts = _points(10, 2)
    pts[3] = np.nan
    cloud = PointCloud2(**encode_xyz32(pts, PointField))
    assert not cloud.is_dense
    kept, _ = xyz_from_cloud(cloud)
    skipped, _ = xyz_from_cloud(cloud, skip_nans=True)
    assert kept.shape == (10, 3) and np.isnan(kept[3]).all()
    assert skipped.shape == (9, 3) and np.isfinite(skipped).all()


def test_malformed_clouds_give_reasons():
    xy = [("x", 0, 7, 1), ("y", 4, 7, 1)]
    assert "no x, y, z" in decode_xyz(xy, 8, 3, 1, bytes(24))[1]
    xyz = xy + [("z", 8, 7, 1)]
    assert "bytes" in decode_xyz(xyz, 12, 3, 1, bytes(20))[1]
    assert "outside the point step" in decode_xyz(xyz, 8, 3, 1, bytes(24))[1]
    assert "datatype" in decode_xyz(xy + [("z", 8, 2, 1)], 12, 3, 1, bytes(36))[1]
    empty, why = decode_xyz([], 0, 0, 0, b"")
    assert why == "" and empty.shape == (0, 3)


def test_labels_are_read_from_a_fused_clouds_label_field():
    """cloud_fusion's layout: x, y, z float32 and a uint8 label, 13 bytes a point."""
    from fruitpack.vision.cloud_codec import decode_labels

    rec = np.zeros(
        3,
        dtype=np.dtype(
            {"names": ["x", "y", "z", "l"], "formats": ["<f4"] * 3 + ["u1"], "offsets": [0, 4, 8, 12], "itemsize": 13}
        ),
    )
    rec["x"], rec["l"] = [1.0, 2.0, 3.0], [0, 1, 1]
    fields = [("x", 0, 7, 1), ("y", 4, 7, 1), ("z", 8, 7, 1), ("label", 12, 2, 1)]
    pts, why = decode_xyz(fields, 13, 3, 1, rec.tobytes())
    labels, why = decode_labels(fields, 13, 3, 1, rec.tobytes())
    assert pts[:, 0].tolist() == [1.0, 2.0, 3.0] and labels.tolist() == [0, 1, 1] and why == ""
    assert decode_labels(fields[:3], 13, 3, 1, rec.tobytes()) == (None, "")  # no label field: no labels
    assert "uint8" in decode_labels(fields[:3] + [("label", 12, 7, 1)], 13, 3, 1, rec.tobytes())[1]
    assert "outside" in decode_labels(fields, 13, 3, 1, rec.tobytes()[:20])[1]
