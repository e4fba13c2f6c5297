"""What the picking loop needs from the world: a `PickingCell` (the robot through ROS, a
simulation, or a test's scripted cell), and the `Grasp` candidates it hands the loop."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field


@dataclass
class Grasp:
    """One candidate as the loop sees it: opaque to the loop but for its target and score."""

    target: int
    score: float
    payload: object = None
    position: Sequence[float] | None = None  # world x, y, z of the grasp (cells that know it)


@dataclass(frozen=True)
class ViewPick:
    """A next-best-view choice: the view, and for the record what the predefined order would
    have taken, the policy, its reason and every candidate's gain."""

    view: str
    list_view: str | None = None
    policy: str = ""
    reason: str = ""
    gains: Mapping[str, float] = field(default_factory=dict)

    def record(self) -> dict:
        return {
            "view": self.view,
            "list_view": self.list_view,
            "policy": self.policy,
            "reason": self.reason,
            "gains": {k: round(float(g), 4) for k, g in self.gains.items()},
        }


@dataclass(frozen=True)
class Inspection:
    """What the inspection (issue 33) made of the held fruit: its grade under the fruit's
    standard, whether it is set aside, the side to put up at release (a unit vector in the
    hand's frame) and the share of its skin the views saw."""

    grade: str
    reject: bool
    best_side: tuple[float, float, float]
    coverage: float
    defects: tuple[dict, ...] = ()  # found: kind, diameter (m), direction in the hand frame
    wall_s: float = 0.0  # the grading's own wall time (the station's motion not included)

    def record(self) -> dict:
        return {
            "grade": self.grade,
            "reject": self.reject,
            "best_side": [round(float(v), 4) for v in self.best_side],
            "coverage": round(float(self.coverage), 4),
            "defects": [dict(d) for d in self.defects],
            "wall_s": round(float(self.wall_s), 4),
        }


class PickingCell:
    """Each method returns its result or raises StepFailed (fruitpack.loop.errors); the loop
    runs each under the state's timeout."""

    views: Sequence[str] = ("top",)
    # Where the arm goes when no view can be reached from where it is; then the views are tried
    # once more from there. None: the loop ends ("no view could be used").
    recovery_view: str | None = None

    def begin_look(self) -> None:
        """A look (one pass over the views) starts: what the cell sensed before is forgotten (a
        nudge or a pick since may have moved the fruit)."""

    def go_to_view(self, view: str) -> None:
        raise NotImplementedError

    def capture(self):
        raise NotImplementedError  # an observation taken after the motion ended

    def segment(self, observation):
        raise NotImplementedError

    def detect_grid(self, observation) -> list[int]:
        raise NotImplementedError  # free cells, in fill order

    def grasps(self, observation, segmentation) -> list[Grasp]:
        raise NotImplementedError  # best first

    def next_view(self, observation, segmentation, visited: Sequence[str]) -> ViewPick | None:
        """The view to look from next after this one gave nothing to pick (next-best-view), or
        None for the predefined order; `visited` are this cycle's views so far, oldest first."""
        return None

    def plan_grasp(self, grasp: Grasp):
        raise NotImplementedError  # a plan, or None when infeasible

    # Set by plan_grasp: whether the planner reached the grasp (final error under the feasibility
    # threshold), also when it refused the plan for a collision or a crooked approach. Left None:
    # a plan returned means reached, None not.
    last_grasp_reached: bool | None = None

    def execute(self, plan) -> None:
        raise NotImplementedError

    def close_gripper(self) -> float:
        raise NotImplementedError  # the width it closed to, m

    def is_held(self, width: float) -> bool:
        raise NotImplementedError

    def plan_dispose(self, cell: int, up=None):
        """A plan that carries the held fruit to the tray cell and lowers it there; `up`: the
        side (hand frame, an Inspection's best_side) to turn towards the sky at release, within
        what the cell can reach (None: the release as it comes)."""
        raise NotImplementedError

    def inspect(self, grasp: Grasp) -> Inspection:
        """The held fruit carried to the inspection and graded (loop.grading). Cells without an
        inspection raise NotImplementedError."""
        raise NotImplementedError

    def put_back(self) -> None:
        """The held fruit carried from wherever the arm stands back over the crate, to be let go
        there by the open step (grading: a fruit inspected that then can go to no cell nor the
        reject area must not be let go at the station). Cells without it raise
        NotImplementedError."""
        raise NotImplementedError

    def plan_reject(self):
        """A plan that carries the held fruit from where it is to the reject area and lowers it
        there (loop.grading: a reject, or a fruit the inspection could not grade)."""
        raise NotImplementedError

    def still_held(self) -> bool:
        raise NotImplementedError  # after the dispose motion

    def open_gripper(self) -> None:
        raise NotImplementedError

    def return_home(self) -> None:
        raise NotImplementedError

    def sim_time(self) -> float:
        return 0.0

    def retune(self, settings) -> None:
        """The operator's new settings (fruitpack.loop.settings.LoopSettings), from the loop's
        next cycle on (PickingLoop.retune calls this between cycles)."""
        raise NotImplementedError

    def take_contact_stops(self) -> list[str]:
        """The guarded motions ("grasp", "dispose") that stopped on contact since the last call
        (cells without a contact guard: none)."""
        return []

    def check_tray(self, placed: set[int]) -> tuple[set[int], set[int]]:
        """The tray seen again before it is called full (issue 32's checked placement), `placed`
        the cells the loop put a fruit into: (those cells, or cells full when the tray was first
        seen, that show no fruit now: it rolled or fell out; other cells that show one: a fruit
        rolled in). Cells that cannot look raise NotImplementedError."""
        raise NotImplementedError

    def new_tray_seen(self) -> bool:
        """A shift (loop.continuous), the tray full: one look for a new tray after the cell's poll
        period; True once a tray shows every fruit cell free (the next detect_grid measures it
        afresh). Cells that cannot wait for one raise NotImplementedError: the loop ends."""
        raise NotImplementedError

    def fruit_seen(self) -> int:
        """A shift, nothing to pick: one look into the crate after the cell's poll period, the
        fruit segmented there; the loop goes on once a look shows more than its first (a refill).
        Cells that cannot wait raise NotImplementedError: the loop ends."""
        raise NotImplementedError

    def crate_refilled(self) -> str:
        """A shift, after a refill was seen: the crate (put back by hand) measured again; what
        was found, for the loop's state. Cells that cannot measure it keep the one they had."""
        return ""

    def plan_nudge(self, observation, segmentation, earlier):
        """When no view gives a grasp: a plan that rolls a fruit away from a crate wall (closed
        fingers, fruitpack.loop.nudge), run with execute(); None when nothing is to be nudged
        or no nudge is feasible. earlier: the plans of the nudges this cycle made, oldest first
        (a fruit still where one left it is pushed another way). The next cycle starts at the
        first view."""
        return None
