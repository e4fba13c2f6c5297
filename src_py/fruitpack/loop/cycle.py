"""What the picking loop decides by (`LoopRules`), and what one cycle of it has done so far
(`Cycle`: looks, nudges, at most one attempt; `Look`: one pass over the views)."""

from __future__ import annotations

from dataclasses import dataclass, field

from fruitpack.loop.records import Attempt
from fruitpack.loop.views import ViewQueue


@dataclass(frozen=True)
class LoopRules:
    """The loop's decisions (fruitpack.yaml `loop`, built by fruitpack.loop.settings): no
    defaults here, so the YAML is the one source."""

    max_placed: int
    max_candidates: int  # planner calls per view before the next view
    min_grasp_score: float  # a view whose best grasp scores less: the other views first, then the best of them
    max_nbv_views: int  # views a cycle takes from cell.next_view before only the predefined ones are left
    max_consecutive_failures: int  # > 0: stop after this many attempts in a row placed nothing (VGN's rule)
    max_nudges: int  # nudges a cycle may make when no view gives a grasp, before the loop ends
    # > 0: a spot where this many approaches failed (a collision reflex, a blocked approach) is
    # not approached again; the loop takes other grasps, other views, then nudges.
    approach_retries: int
    failed_spot_radius: float = 0.02  # m: grasps this close to a failed approach's are at its spot
    # A shift: a full tray and a crate with nothing to pick are waited out (cell.wait_for_tray,
    # cell.wait_for_fruit) instead of ending the loop; the loop ends when stopped.
    continuous: bool = False
    # The tray seen again before it is called full: a filled cell that shows no fruit (its fruit
    # rolled or fell out) is filled again, once a tray; cell.check_tray.
    check_full_tray: bool = False
    # Grading (issue 33): each held fruit is inspected (cell.inspect) before the tray; a reject,
    # or a fruit the inspection could not grade, goes to the reject area (cell.plan_reject),
    # and a sound one into its cell with its best side up.
    grading: bool = False


@dataclass
class Cycle:
    """One cycle of the loop (looks, nudges, at most one attempt): what it has done so far."""

    index: int  # the attempt it would make
    t0: float  # wall time it started
    sim0: float  # robot-clock time it started
    calls: int = 0  # grasps sent to the planner
    reached: int = 0  # of them, grasps the planner reached
    nudge_on: tuple | None = None  # (observation, segmentation) of the first view that segmented fruit
    nudges: list[object] = field(default_factory=list)  # the plans of its nudges, oldest first
    views_before: int = 0  # views of its looks before the current one
    nbv: list[dict] = field(default_factory=list)  # its next-best-view steps (ViewPick.record), oldest first

    def take_calls(self) -> tuple[int, int]:
        calls, reached, self.calls, self.reached = self.calls, self.reached, 0, 0
        return calls, reached

    def take_nbv(self) -> list[dict]:
        steps, self.nbv = self.nbv, []
        return steps


@dataclass
class Look:
    """What one pass over the views gave: an attempt, or None with the reason."""

    attempt: Attempt | None
    reason: str = ""
    unreachable: bool = False  # every view failed at the motion to it
    views: ViewQueue | None = None
