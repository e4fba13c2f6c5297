"""Two runs of one table (the same command and seeds on two commits) compared row by row: each
rate's difference, after - before, with Newcombe's 95 % interval (fruitpack.stats). The runs
are independent samples of the same scenes, so the interval is for two independent rates."""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

from fruitpack.stats import difference_interval

# rate: (successes, denominator), keys of a scene's summary.json
RATES = {
    "success_rate": ("placed", "trials"),
    "success_per_attempt": ("placed", "attempts"),
    "clearance": ("placed", "fruit_present"),
    "grasp_feasibility": ("planner_reached", "planner_calls"),
}


@dataclass
class RateDifference:
    row: str
    rate: str
    before: tuple[int, int]  # successes, denominator
    after: tuple[int, int]
    difference: float | None  # after - before; None when a denominator is 0
    interval: list[float] | None

    @property
    def contains_zero(self) -> bool:
        return self.interval is None or self.interval[0] <= 0.0 <= self.interval[1]


def row_counts(table_dir: Path) -> dict[str, dict[str, int]]:
    """Each row folder's counts, summed over its finished scenes (those with a summary.json)."""
    out: dict[str, dict[str, int]] = {}
    for summary in sorted(Path(table_dir).glob("*/scene_*/summary.json")):
        s = json.loads(summary.read_text())
        counts = out.setdefault(summary.parent.parent.name, {})
        for key in {k for pair in RATES.values() for k in pair}:
            counts[key] = counts.get(key, 0) + int(s[key])
    return out


def compare_tables(before: Path, after: Path) -> list[RateDifference]:
    """Every rate of every row both tables have; ValueError naming the rows only one has."""
    a, b = row_counts(before), row_counts(after)
    if not a or not b:
        raise ValueError(f"no finished scene in {before if not a else after}")
    if set(a) != set(b):
        only = sorted(set(a) ^ set(b))
        raise ValueError(f"rows in one table only: {', '.join(only)}")
    out = []
    for row in sorted(a):
        for rate, (s, n) in RATES.items():
            d = difference_interval(b[row][s], b[row][n], a[row][s], a[row][n])
            out.append(
                RateDifference(
                    row,
                    rate,
                    (a[row][s], a[row][n]),
                    (b[row][s], b[row][n]),
                    None if d is None else d[0],
                    None if d is None else d[1],
                )
            )
    return out


def markdown(diffs: list[RateDifference], before: str, after: str) -> str:
    lines = [f"| row | rate | {before} | {after} | after - before (95 % CI) |", "|---|---|---|---|---|"]
    for d in diffs:
        change = "-" if d.interval is None else f"{d.difference:+.2f} [{d.interval[0]:+.2f}, {d.interval[1]:+.2f}]"
        flag = "" if d.contains_zero else " (0 outside)"
        lines.append(
            f"| {d.row} | {d.rate} | {d.before[0]}/{d.before[1]} | {d.after[0]}/{d.after[1]} | {change}{flag} |"
        )
    inside = sum(d.contains_zero for d in diffs)
    lines.append(f"\n{inside} of {len(diffs)} intervals of the difference contain 0.")
    return "\n".join(lines)
