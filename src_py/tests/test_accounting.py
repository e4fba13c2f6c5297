"""The shift's accounting (fruitpack.experiments.accounting): placements checked against the
filled cells in mm, and every fruit in exactly one place."""

import dataclasses

import numpy as np
import pytest

from fruitpack.experiments.accounting import ShiftLedger, check_tray, nearest_cell, shift_summary
from fruitpack.workcell import tray


@pytest.fixture
def moved_tray():
    """The workcell's tray as a swap leaves it: 6 mm and 3 deg off the YAML's pose."""
    t = tray()
    return dataclasses.replace(t, center_xy=t.center_xy + [0.004, -0.0045], yaw=t.yaw + np.deg2rad(3.0))


def at(t, cell, dx_mm=0.0, dy_mm=0.0):
    """World position of a fruit centre `dx, dy` mm off `cell`'s centre in the tray's frame."""
    return t.cell_center_world(*cell) + t.rotation() @ np.array([dx_mm, dy_mm, 30.0]) / 1e3


def test_errors_are_centre_distances_in_the_trays_frame(moved_tray):
    t = moved_tray
    a, b, c = t.fruit_cells()[:3]
    check = check_tray(t, {1: at(t, a, 3, 4), 2: at(t, b, -30, 20), 3: at(t, c)}, [a, b, c])
    assert check.in_cells == {1: a, 2: b, 3: c}
    assert check.errors_mm[1] == pytest.approx(5.0, abs=1e-6)
    assert check.errors_mm[2] == pytest.approx(np.hypot(30, 20), abs=1e-6)
    assert check.errors_mm[3] == pytest.approx(0.0, abs=1e-6)
    assert check.out_of_cell == [] and check.empty_filled == []


def test_a_fruit_outside_its_square_or_sharing_a_cell_is_out_of_cell(moved_tray):
    t = moved_tray
    half_mm = 1e3 * t.pitch / 2
    a, b, c, d = t.fruit_cells()[:4]
    fruit = {
        1: at(t, a, half_mm - 1),  # inside the square by 1 mm
        2: at(t, b, 5),
        3: at(t, b, -20),  # a second fruit in b, further from its centre
        4: at(t, c, 3),  # in a cell the loop never filled (it rolled there)
    }
    check = check_tray(t, fruit, [a, b, d])
    assert check.in_cells == {1: a, 2: b}
    assert check.out_of_cell == [3, 4]
    assert check.empty_filled == [d]
    assert check.on_tray == 4
    # Nearest cell of a fruit pushed 60 mm along the tray's x (beyond its half pitch of 42.5):
    # the neighbouring cell, 25 mm from its centre.
    cell, offset = nearest_cell(t, at(t, a, 60))
    assert cell != a and np.hypot(*offset) * 1e3 == pytest.approx(1e3 * t.pitch - 60, abs=1e-6)


def test_every_fruit_ends_in_exactly_one_place():
    ledger = ShiftLedger()
    ledger.arrive(range(0, 15))  # the first fill
    for fid in range(0, 11):
        ledger.leave(fid, "tray")  # tray 1 taken away with 11 fruit
    ledger.arrive(range(100, 115))  # the refill
    ledger.leave(100, "elsewhere")  # dropped on the floor, picked up by the operator
    with pytest.raises(ValueError, match="already ended in tray"):
        ledger.leave(3, "crate")
    with pytest.raises(ValueError, match="arrived twice"):
        ledger.arrive([114, 200])
    with pytest.raises(ValueError, match="never arrived"):
        ledger.leave(999, "tray")
    with pytest.raises(ValueError, match="unknown place"):
        ledger.leave(101, "bin")
    with pytest.raises(ValueError, match=r"ended nowhere"):
        ledger.close({fid: "crate" for fid in range(11, 15)})  # 101-114 forgotten
    assert not ledger.balanced()
    ledger.close({**{fid: "tray" for fid in range(101, 110)}, **{fid: "crate" for fid in range(110, 115)}})
    assert ledger.counts() == {"fruit_in": 30, "tray": 20, "reject": 0, "crate": 9, "elsewhere": 1}
    assert ledger.balanced()


def test_the_shift_summary_has_specs_keys_with_real_figures(moved_tray):
    t = moved_tray
    cells = t.fruit_cells()
    full = check_tray(t, {i: at(t, c, 4, 3) for i, c in enumerate(cells)}, cells)
    one_off = check_tray(t, {100: at(t, cells[0], 2), 101: at(t, cells[1], 50)}, cells[:2])
    ledger = ShiftLedger()
    ledger.arrive(range(len(cells)))
    ledger.arrive([100, 101, 102])
    ledger.close({**{i: "tray" for i in range(len(cells))}, 100: "tray", 101: "tray", 102: "crate"})
    s = shift_summary(ledger, [full, one_off], trays_completed=1, sim_time_s=1800.0)
    n = len(cells)
    assert (s["fruit_in"], s["in_tray"], s["left_in_crate"], s["elsewhere"]) == (n + 3, n + 2, 1, 0)
    assert s["accounting_balanced"] and s["rejected"] == 0
    assert s["out_of_cell"] == 1 and s["out_of_cell_share"] == pytest.approx(1 / (n + 2))
    lo, hi = s["out_of_cell_share_ci95"]
    assert lo < 1 / (n + 2) < hi
    assert s["placed_per_hour"] == pytest.approx(2 * (n + 1))
    assert s["placement_error_mm"] == pytest.approx(5.0)
    assert s["defect_recall"] is None and s["best_side_up_share"] is None


def test_the_cell_square_is_taken_in_the_trays_frame():
    """A fruit 40 mm off its cell's centre along both tray axes is in its cell on a tray turned
    30 deg; in world axes the same offset is 54.6 mm along x, past the half pitch."""
    t = dataclasses.replace(tray(), yaw=tray().yaw + np.deg2rad(30.0))
    a = t.fruit_cells()[5]
    check = check_tray(t, {7: at(t, a, 40, -40)}, [a])
    assert check.in_cells == {7: a} and check.errors_mm[7] == pytest.approx(np.hypot(40, 40), abs=1e-6)
