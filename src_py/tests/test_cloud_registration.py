"""Cloud registration (the C++ core, PCL filters) on simulated L515-like depth: accuracy
against the true surfaces, coverage of the visible fruit, outlier removal, bad input."""

import numpy as np
import pytest
from scipy.spatial import cKDTree

from fruitpack import _core
from fruitpack.sim.camera import DepthModel
from fruitpack.sim.world import SimWorld


def backproject_all(depth, K):
    v, u = np.nonzero(depth > 0)
    z = depth[v, u]
    return np.column_stack([(u - K[0, 2]) / K[0, 0] * z, (v - K[1, 2]) / K[1, 1] * z, z]), v, u


@pytest.fixture(scope="module")
def frames():
    """Three scenes seen from the top view: (ideal depth, sensor depth, instances, K)."""
    out = []
    for fruit, seed in (("apple", 3), ("orange", 1), ("lemon", 2)):
        world = SimWorld.build(fruit, 15, seed, ideal_depth=True)
        world.settle()
        frame = world.render("top_view")
        noisy = DepthModel.from_config().apply(frame.depth, np.random.default_rng(seed))
        out.append((frame.depth, noisy, frame.instances, frame.intrinsics.K))
        world.close()
    return out


def test_filtered_points_lie_on_the_true_surfaces_and_keep_the_fruit_rims(frames):
    reg = _core.CloudRegistration()
    for ideal, noisy, instances, K in frames:
        points, info = reg.process(noisy, K)
        assert info["warning"] == "" and len(points) > 1000
        truth, v, u = backproject_all(ideal, K)
        tree = cKDTree(truth)
        d, _ = tree.query(points)
        assert np.mean(d < 0.003) >= 0.99, f"only {np.mean(d < 0.003):.3f} of points within 3 mm"
        # Coverage: points sampled on the truly visible fruit surfaces have a filtered point near.
        fruit = instances[v, u] > 0
        rng = np.random.default_rng(0)
        sample = truth[fruit][rng.choice(fruit.sum(), size=2000, replace=False)]
        near, _ = cKDTree(points).query(sample)
        assert np.mean(near < 0.005) >= 0.90, f"only {np.mean(near < 0.005):.3f} of the fruit surface covered"


def test_one_percent_random_outliers_are_removed(frames):
    ideal, noisy, _, K = frames[0]
    rng = np.random.default_rng(1)
    corrupted = noisy.copy()
    valid = np.flatnonzero(corrupted > 0)
    hit = rng.choice(valid, size=valid.size // 100, replace=False)
    # Flying pixels: random depth between the camera and the table, far from any surface.
    corrupted.flat[hit] = rng.uniform(0.3, 0.55, size=hit.size)
    reg = _core.CloudRegistration()
    clean, _ = reg.process(noisy, K)
    dirty, _ = reg.process(corrupted, K)
    truth, _, _ = backproject_all(ideal, K)
    tree = cKDTree(truth)
    outliers_in = np.sum(tree.query(backproject_all(corrupted, K)[0])[0] > 0.01)
    outliers_out = np.sum(tree.query(dirty)[0] > 0.01) - np.sum(tree.query(clean)[0] > 0.01)
    assert outliers_in > 1000
    assert outliers_out <= 0.05 * outliers_in, f"{outliers_out} of {outliers_in} outliers survived"


def test_statistical_filter_and_masks(frames):
    _, noisy, instances, K = frames[0]
    o = _core.CloudRegistrationOptions()
    o.outlier_removal = "statistical"
    points, info = _core.CloudRegistration(o).process(noisy, K)
    assert len(points) > 1000 and info["warning"] == ""
    mask = (instances == 1).astype(np.uint8)
    one, _ = _core.CloudRegistration().process(noisy, K, mask)
    assert 0 < len(one) < len(points) / 5
    # 16UC1 millimetres (realsense2_camera) are the same image as float metres.
    mm = np.round(noisy * 1000).astype(np.uint16)
    from_mm, _ = _core.CloudRegistration().process(mm, K)
    from_m, _ = _core.CloudRegistration().process((mm * np.float32(0.001)).astype(np.float32), K)
    np.testing.assert_allclose(np.sort(from_mm, axis=0), np.sort(from_m, axis=0), atol=1e-6)


def test_empty_or_invalid_depth_gives_an_empty_cloud_and_a_warning():
    K = np.array([[460.0, 0, 319.5], [0, 460.0, 239.5], [0, 0, 1]])
    reg = _core.CloudRegistration()
    for depth in (
        np.zeros((480, 640), np.float32),
        np.full((480, 640), np.nan, np.float32),
        np.full((480, 640), 0.1, np.float32),
    ):
        points, info = reg.process(depth, K)
        assert points.shape == (0, 3) and "no valid depth" in info["warning"]
    with pytest.raises(ValueError):
        reg.process(np.zeros((4, 4, 3), np.float32), K)
    with pytest.raises(ValueError):
        reg.process(np.zeros((480, 640), np.float32), np.zeros((3, 3)))
    with pytest.raises(ValueError):
        reg.process(np.zeros((480, 640), np.float32), K, np.zeros((10, 10), np.uint8))
