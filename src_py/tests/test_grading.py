"""Grades and best sides under grading.yaml's apple standard (unit tier): the grade boundaries at
the standard's bruise sizes, aggregation of lesser bruises, rot as a reject, and the best side of
fruit with one, two and no defects."""

import numpy as np
import pytest

from fruitpack.grading import Defect, best_side, load_standard, side_clearance
from fruitpack.grading.standard import GradingStandard

R = 0.036  # m: a 72 mm apple


def bruise(d_mm, direction=(0.0, 0.0, 1.0), kind="bruise"):
    return Defect(kind, tuple(np.asarray(direction, float) / np.linalg.norm(direction)), d_mm / 1000.0)


@pytest.fixture(scope="module")
def apple() -> GradingStandard:
    return load_standard("apple")


@pytest.mark.parametrize(
    "d_mm, grade",
    [(15.8, "extra_fancy"), (16.0, "fancy"), (22.1, "fancy"), (22.4, "utility"), (28.5, "utility"), (28.7, "reject")],
)
def test_one_bruise_grades_at_the_washington_sizes(apple, d_mm, grade):
    # WAC 16-403-174: injury above 15.9 mm, damage above 22.2 mm, serious damage above 28.6 mm.
    assert apple.grade([bruise(d_mm)]) == grade


def test_lesser_bruises_aggregate_by_area(apple):
    # Two 13 mm bruises are each below injury, together a circle of 18.4 mm: not extra fancy.
    two = [bruise(13.0, (0, 0, 1)), bruise(13.0, (1, 0, 0))]
    assert apple.summed_diameter(two, "bruise") == pytest.approx(0.0184, abs=1e-4)
    assert apple.grade(two) == "fancy"
    assert apple.grade(two[:1]) == "extra_fancy"


def test_any_rot_rejects_and_scars_use_their_own_limits(apple):
    assert apple.grade([bruise(3.0, kind="rot")]) == "reject"
    assert apple.is_reject([bruise(3.0, kind="rot")])
    # A 20 mm scar and a 20 mm bruise are summed per kind, not across kinds: each is fancy.
    mixed = [bruise(20.0, (0, 0, 1)), bruise(20.0, (1, 0, 0), kind="scar")]
    assert apple.grade(mixed) == "fancy"
    assert apple.grade([]) == "extra_fancy"


def test_best_side_is_opposite_a_single_defect():
    d = np.array([0.3, -0.5, 0.8])
    d /= np.linalg.norm(d)
    side, clearance = best_side([bruise(20.0, d)], R)
    angle = np.degrees(np.arccos(np.clip(side @ -d, -1, 1)))
    assert angle < 3.0  # the candidates are 4.5 deg apart
    assert np.degrees(clearance) == pytest.approx(180.0 - np.degrees(0.010 / R), abs=3.0)


def test_best_side_lies_between_two_defects_on_a_great_circle():
    # Defects at +x and +y: the best side is the far side, along -(x + y) / sqrt 2 in the plane
    # or any point equally far from both; it is at least 135 deg minus the radius from each.
    defects = [bruise(10.0, (1, 0, 0)), bruise(10.0, (0, 1, 0))]
    side, clearance = best_side(defects, R)
    assert np.degrees(clearance) > 120.0
    assert side_clearance(defects, R, side)[0] == pytest.approx(clearance)
    # The defect's own centre is inside it: negative clearance.
    assert side_clearance(defects, R, (1, 0, 0))[0] < 0


def test_best_side_up_follows_the_fruit_orientation(apple):
    defects = [bruise(20.0, (0, 0, 1))]  # on the body's +z
    assert not apple.best_side_up(defects, R, (0, 0, 1))  # defect on top
    assert apple.best_side_up(defects, R, (0, 0, -1))  # turned over
    assert apple.best_side_up(defects, R, (1, 0, -0.2))  # on its side, defect out of sight from above
    assert not apple.best_side_up(defects, R, (1, 0, 0.6))  # tilted 31 deg towards the defect
    assert apple.best_side_up([], R, (0, 0, 1))  # a perfect fruit: any side


def test_bad_defects_and_unknown_kinds_are_refused():
    with pytest.raises(ValueError, match="unknown defect kind"):
        Defect("hail", (0, 0, 1), 0.01)
    with pytest.raises(ValueError, match="unit vector"):
        Defect("bruise", (0, 0, 2), 0.01)
    with pytest.raises(ValueError, match="positive"):
        Defect("bruise", (0, 0, 1), float("nan"))
    with pytest.raises(ValueError, match="no grading standard for 'banana'"):
        load_standard("banana")


def test_a_defect_survives_its_dict():
    d = bruise(12.5, (0, 1, 1))
    assert Defect.from_dict(d.to_dict()) == d
