import math

import pytest

from fruitpack.stats import difference_interval, paired_difference, wilson_interval


def test_wilson_matches_the_closed_form_at_known_points():
    # 81 of 100: the textbook Wilson interval is [0.7222, 0.8749]
    low, high = wilson_interval(81, 100)
    assert low == pytest.approx(0.7222, abs=1e-4) and high == pytest.approx(0.8749, abs=1e-4)
    # all 9 of 9: the interval is not the degenerate [1, 1]; its low end is n / (n + z^2)
    low, high = wilson_interval(9, 9)
    assert high == 1.0 and low == pytest.approx(9 / (9 + 1.959964**2), abs=1e-5)


def test_wilson_contains_the_point_and_narrows_with_n():
    widths = []
    for n in (10, 100, 1000):
        low, high = wilson_interval(0.3 * n, n)
        assert low < 0.3 < high
        widths.append(high - low)
    assert widths[0] > widths[1] > widths[2]


def test_wilson_without_trials_is_none_and_bad_counts_raise():
    assert wilson_interval(0, 0) is None
    with pytest.raises(ValueError):
        wilson_interval(5, 4)


def test_paired_difference_cancels_the_scenes_difficulty():
    a = [0.9, 0.5, 0.7, 0.95]
    b = [0.8, 0.4, 0.6, 0.85]  # every scene 0.1 lower: the difference is exact
    mean, (low, high) = paired_difference(a, b)
    assert mean == pytest.approx(0.1) and low == pytest.approx(0.1) and high == pytest.approx(0.1)
    mean, (low, high) = paired_difference([1.0, 0.0, 1.0, 0.0], [0.0, 1.0, 0.0, 1.0])
    assert mean == 0.0 and low < -0.5 and high > 0.5 and math.isfinite(high)


def test_difference_interval_matches_newcombes_worked_example():
    # Newcombe (1998), Stat. Med. 17:873, table II, example (a): 56/70 against 48/80, method 10.
    d, (low, high) = difference_interval(56, 70, 48, 80)
    assert d == pytest.approx(0.2)
    assert (low, high) == (pytest.approx(0.0524, abs=1e-4), pytest.approx(0.3339, abs=1e-4))
    # equal counts: the interval is symmetric about 0 and wide at small n
    d, (low, high) = difference_interval(3, 5, 3, 5)
    assert d == 0 and low == pytest.approx(-high) and high > 0.4
    assert difference_interval(0, 0, 1, 2) is None
