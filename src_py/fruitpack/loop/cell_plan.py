"""A plan as the robot cell keeps it between the loop's steps: the planner's answer and how it is
to be run (fruitpack.loop.robot_cell)."""

from __future__ import annotations

from dataclasses import dataclass

from fruitpack.loop import io


@dataclass
class CellPlan:
    kind: str  # view, grasp, dispose, return, nudge
    planned: io.Planned
    opening: float | None = None  # fingers moved to this before the motion
    nudge: object = None
