"""What the picking loop records: one `Attempt` per fruit it committed to, appended to
attempts.jsonl as the attempt ends (a run killed half way loses nothing and resumes from it),
and the `LoopResult` of a run."""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass, field
from pathlib import Path


@dataclass
class Attempt:
    index: int
    view: str
    target: int
    grasp_score: float
    candidates_tried: int  # planner calls on this view until one was feasible (the last)
    held: bool
    placed: bool
    dropped: bool
    cell: int | None
    reason: str
    grip_width: float
    views_used: int
    sim_time_s: float
    wall_s: float
    started_wall: float
    perception_ms: float = 0.0  # wall time of segmentation and grasp detection on the view used
    # The frame the grasp was decided on to the decision (SPEC's frame_to_grasp): its age on the
    # robot's clock when it came, then wall ms per stage (segment, detect_grid, generate_grasps,
    # plan_grasp), and their sum.
    frame_to_grasp_ms: float | None = None
    frame_to_grasp_stages_ms: dict[str, float] = field(default_factory=dict)
    approach_error_mm: float = 0.0  # TCP to grasp pose when the fingers closed (cells that measure it)
    closed: bool = True  # the gripper closed on the target (SPEC's attempt); False: the approach failed
    planner_calls: int = 0  # grasps sent to the planner since the last attempt, every view
    planner_reached: int = 0  # of them, grasps the planner reached (SPEC: final error under the threshold)
    dependency_wait_s: float = 0.0  # wall time this attempt spent waiting for a dependency to come back
    dependency_waits: list[str] = field(default_factory=list)  # what was down, one entry per outage
    # Where the attempt's time went: wall and robot-clock (sim) seconds per state, every view
    # and every try of the cycle included, so that a slow loop shows which step to make faster.
    state_wall_s: dict[str, float] = field(default_factory=dict)
    state_sim_s: dict[str, float] = field(default_factory=dict)
    nudges: int = 0  # fruit nudged away from a crate wall during the cycle, before this attempt's grasp
    # The cell of a dispose that stopped on its way (a collision reflex): the fingers still open
    # where the arm stopped, often over that cell, so the fruit may lie there; later attempts skip it.
    cell_tried: int | None = None
    grasp_position: list[float] | None = None  # world x, y, z of the grasp, where the cell gave it
    contact_stops: list[str] = field(default_factory=list)  # guarded motions ended by contact ("grasp", "dispose")
    nbv: list[dict] = field(default_factory=list)  # next-best-view steps since the last attempt (ViewPick.record)
    tray: int = 0  # which tray of a shift the attempt's cell is on (0: the first; loop.continuous)
    # Grading (loop.grading): the inspection's finding (Inspection.record, None: not inspected)
    # and whether the fruit was let go in the reject area (a reject, or one it could not grade).
    inspection: dict | None = None
    rejected: bool = False
    release_tilt_deg: float = 0.0  # the release's turn about the fingers' axis that put the best side up


@dataclass
class LoopResult:
    attempts: list[Attempt]
    placed: int
    stop_reason: str
    wall_s: float
    unattempted_planner_calls: int = 0  # sent after the last attempt, none feasible
    unattempted_planner_reached: int = 0  # of them, reached but refused (collision, crooked approach)
    unattempted_nbv: list[dict] = field(default_factory=list)  # next-best-view steps after the last attempt
    trays: int = 1  # trays the run put fruit on or waited for (a shift's new trays counted)

    def after_last(self) -> dict:
        """What the loop did after its last attempt, under the summary's keys."""
        return {
            "unattempted_planner_calls": self.unattempted_planner_calls,
            "unattempted_planner_reached": self.unattempted_planner_reached,
            "unattempted_nbv": list(self.unattempted_nbv),
        }


class AttemptLog:
    """attempts.jsonl: read whole when a run starts (to resume), one line appended per attempt.
    path None: nothing is kept."""

    def __init__(self, path: Path | None):
        self.path = path

    def previous(self) -> list[dict]:
        if self.path is None or not self.path.exists():
            return []
        return [json.loads(line) for line in self.path.read_text().splitlines() if line.strip()]

    def append(self, attempt: Attempt) -> None:
        if self.path is None:
            return
        self.path.parent.mkdir(parents=True, exist_ok=True)
        with open(self.path, "a") as f:
            f.write(json.dumps(asdict(attempt)) + "\n")
            f.flush()


def rounded_seconds(seconds: dict[str, float]) -> dict[str, float]:
    """Per-state seconds to the millisecond, as attempts.jsonl keeps them."""
    return {k: round(v, 3) for k, v in seconds.items()}
