"""Two runs of a table compared row by row (fruitpack.experiments.table_compare) on made-up
scene summaries: the counts summed per row, the difference and its interval, rows missing."""

import json

import pytest

from fruitpack.experiments.table_compare import compare_tables, markdown


def write(table, row, seed, **counts):
    d = table / row / f"scene_000_seed_{seed}"
    d.mkdir(parents=True)
    base = {"placed": 0, "trials": 0, "attempts": 0, "fruit_present": 0, "planner_reached": 0, "planner_calls": 0}
    (d / "summary.json").write_text(json.dumps(base | counts))


def test_rates_are_compared_per_row_with_an_interval(tmp_path):
    before, after = tmp_path / "before", tmp_path / "after"
    counts = dict(trials=5, attempts=5, fruit_present=5, planner_reached=6, planner_calls=6)
    write(before, "network_apple", 700, placed=5, **counts)
    write(after, "network_apple", 700, placed=0, **counts)
    diffs = {d.rate: d for d in compare_tables(before, after)}
    s = diffs["success_rate"]
    assert (s.before, s.after, s.difference) == ((5, 5), (0, 5), pytest.approx(-1.0))
    assert -1.0 <= s.interval[0] < s.interval[1] < 0  # 5/5 against 0/5: 0 is outside
    assert not s.contains_zero and diffs["clearance"].difference == pytest.approx(-1.0)
    assert diffs["grasp_feasibility"].difference == 0 and diffs["grasp_feasibility"].contains_zero
    text = markdown(list(diffs.values()), "before", "after")
    assert "| network_apple | success_rate | 5/5 | 0/5 | -1.00" in text and "(0 outside)" in text


def test_rows_in_one_table_only_are_an_error(tmp_path):
    write(tmp_path / "a", "network_apple", 700, placed=1, trials=1)
    write(tmp_path / "b", "network_orange", 700, placed=1, trials=1)
    with pytest.raises(ValueError, match="rows in one table only: network_apple, network_orange"):
        compare_tables(tmp_path / "a", tmp_path / "b")
    with pytest.raises(ValueError, match="no finished scene"):
        compare_tables(tmp_path / "a", tmp_path / "empty")
