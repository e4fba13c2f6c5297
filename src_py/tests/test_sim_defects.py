"""The field profile's skin defects (unit tier): the draws' shares and sizes against
realism.yaml, reproducibility per stream, and the cap's geometry (its edge on the skin, its top
CAP_HEIGHT proud)."""

import numpy as np
import pytest

from fruitpack.grading import load_standard
from fruitpack.sim.defects import CAP_HEIGHT, cap_sphere, draw_defects, surface_distance
from fruitpack.sim.fruit_shapes import round_fruit_vertices
from fruitpack.sim.realism import load_realism
from fruitpack.stats import wilson_interval

SKIN = [0.75, 0.08, 0.08]


@pytest.fixture(scope="module")
def apple_cfg():
    return load_realism()["defects"]["apple"]


def test_shares_and_sizes_follow_the_yaml(apple_cfg):
    rng = np.random.default_rng(7)
    n = 20000
    carried = {k: 0 for k in apple_cfg}
    for _ in range(n):
        defects, colours = draw_defects(apple_cfg, SKIN, rng)
        assert len(colours) == len(defects)
        for kind in {d.kind for d in defects}:
            carried[kind] += 1
        for d in defects:
            lo, hi = apple_cfg[d.kind]["diameter"]
            assert lo <= d.diameter <= hi
    for kind, c in apple_cfg.items():
        low, high = wilson_interval(carried[kind], n)
        assert low <= c["share"] <= high, (kind, carried[kind] / n)


def test_every_grade_occurs_and_rejects_are_a_few_percent(apple_cfg):
    standard = load_standard("apple")
    rng = np.random.default_rng(11)
    grades = [standard.grade(draw_defects(apple_cfg, SKIN, rng)[0]) for _ in range(5000)]
    share = {g: grades.count(g) / len(grades) for g in standard.grades}
    assert all(share[g] > 0 for g in standard.grades), share
    # Rot alone rejects 5 %; bruises and scars past serious damage add a few more.
    assert 0.05 < share["reject"] < 0.15, share


def test_draws_repeat_per_stream(apple_cfg):
    a = [draw_defects(apple_cfg, SKIN, np.random.default_rng(3)) for _ in range(2)]
    assert a[0] == a[1]
    assert draw_defects(None, SKIN, np.random.default_rng(3)) == ([], [])


def test_bruise_colour_is_the_skin_darkened(apple_cfg):
    rng = np.random.default_rng(0)
    for _ in range(200):
        defects, colours = draw_defects(apple_cfg, SKIN, rng)
        for d, c in zip(defects, colours):
            if d.kind == "bruise":
                assert np.all(np.asarray(c) <= np.maximum(SKIN, apple_cfg["bruise"]["colour"]) + 1e-9)
                assert sum(c) < sum(SKIN)


@pytest.mark.parametrize("diameter", [0.0064, 0.02, 0.035])
def test_the_cap_meets_the_skin_at_its_edge(diameter):
    s = 0.036
    rho, centre = cap_sphere(s, diameter)
    theta = diameter / (2 * s)
    edge = s * np.array([np.sin(theta), 0.0, np.cos(theta)])
    assert np.linalg.norm(edge - [0, 0, centre]) == pytest.approx(rho, rel=1e-9)
    assert centre + rho == pytest.approx(s + CAP_HEIGHT)
    assert rho < s  # the sphere stays inside but for the cap


def test_surface_distance_of_a_mesh_matches_its_ellipsoid():
    half = [0.036, 0.035, 0.032]
    v = round_fruit_vertices(half)
    for d in ([0, 0, 1], [1, 0, 0], [0.6, 0.0, 0.8]):
        d = np.asarray(d, float) / np.linalg.norm(d)
        # The hull of 162 points lies inside the ellipsoid, within a few percent.
        assert surface_distance(d, vertices=v) == pytest.approx(surface_distance(d, half_axes=half), rel=0.03)
    assert surface_distance([0, 0, 1], half_axes=half) == pytest.approx(0.032)
