"""The picking loop's state machine against a scripted cell: stop rules, the next candidate
on an infeasible plan, the next view when nothing is graspable, drops, timeouts with
retries, and attempts.jsonl written as it goes and resumed from."""

import dataclasses
import json
import time
from types import SimpleNamespace

import pytest

from fruitpack.loop.cell import Grasp, PickingCell, ViewPick
from fruitpack.loop.cycle import LoopRules
from fruitpack.loop.errors import DependencyDown, StepFailed
from fruitpack.loop.metrics import summarise
from fruitpack.loop.picking_loop import PickingLoop
from fruitpack.loop.steps import DEFAULT_LIMITS, Backoff, State, StepLimits

# The rules of these tests: every mechanism off (no minimum score, nudges or spot memory) unless
# a test turns it on; fruitpack.yaml's own are checked in test_loop_episode.
TEST_RULES = LoopRules(
    max_placed=1000,
    max_candidates=5,
    min_grasp_score=0.0,
    max_nbv_views=2,
    max_consecutive_failures=0,
    max_nudges=0,
    approach_retries=0,
)


def make_loop(cell, attempts_path=None, **kwargs):
    """A PickingLoop with TEST_RULES, the rules named in kwargs changed."""
    rules = {k: kwargs.pop(k) for k in list(kwargs) if k in LoopRules.__dataclass_fields__}
    return PickingLoop(cell, dataclasses.replace(TEST_RULES, **rules), attempts_path, **kwargs)


class ScriptedCell(PickingCell):
    def __init__(
        self,
        fruit=3,
        cells=5,
        views=("top",),
        infeasible=(),
        slip_on=(),
        empty_views=(),
        capture_failures=0,
        hang_capture=0.0,
        infeasible_views=(),
        abort_approach=0,
        view_scores=None,
    ):
        self.views = views
        self.fruit = list(range(fruit))
        self.free = list(range(cells))
        self.infeasible = set(infeasible)  # (fruit, candidate rank) the planner cannot reach
        self.slip_on = set(slip_on)  # attempt indices whose fruit slips during disposal
        self.empty_views = set(empty_views)
        self.infeasible_views = set(infeasible_views)  # every plan from these views fails
        self.abort_approach = abort_approach  # this many grasp trajectories stop half way
        self.view_scores = view_scores or {}  # view -> best grasp score seen from it
        self.capture_failures = capture_failures
        self.hang_capture = hang_capture
        self.view, self.holding, self.attempt, self.calls = None, None, 0, []
        self.t = 0.0

    def go_to_view(self, view):
        self.view = view
        self.t += 2.0

    def capture(self):
        if self.hang_capture:
            hang, self.hang_capture = self.hang_capture, 0.0
            time.sleep(hang)
        if self.capture_failures:
            self.capture_failures -= 1
            raise StepFailed("no frame since the motion ended")
        return {"view": self.view}

    def segment(self, obs):
        return [] if obs["view"] in self.empty_views else list(self.fruit)

    def detect_grid(self, obs):
        return list(self.free)

    def grasps(self, obs, seg):
        best = self.view_scores.get(self.view, 1.0)
        return [Grasp(f, best - 0.1 * r, (f, r)) for f in seg[:1] for r in range(3)]

    def plan_grasp(self, g):
        self.calls.append(("plan", g.payload))
        if g.payload in self.infeasible or self.view in self.infeasible_views:
            return None
        return ("grasp", g.target)

    def execute(self, plan):
        self.t += 3.0
        if plan[0] == "grasp" and self.abort_approach:
            self.abort_approach -= 1
            raise StepFailed("grasp trajectory not executed: stale joint states")
        if plan[0] == "grasp":
            self.holding = plan[1]

    def close_gripper(self):
        return 0.07 if self.holding is not None else 0.0

    def is_held(self, width):
        return width > 0.01

    def plan_dispose(self, cell):
        return ("dispose", cell)

    def still_held(self):
        slipped = self.attempt in self.slip_on
        f = self.holding
        self.fruit.remove(f)
        if not slipped:
            self.free.pop(0)
        return not slipped

    def open_gripper(self):
        if self.holding is not None:
            self.attempt += 1
        self.holding = None

    def return_home(self):
        self.t += 1.0

    def sim_time(self):
        return self.t


def test_all_fruit_are_placed_and_the_loop_ends_when_none_is_left(tmp_path):
    states = []
    loop = make_loop(ScriptedCell(fruit=3), tmp_path / "attempts.jsonl", on_state=lambda s, n: states.append(s))
    result = loop.run()
    assert result.placed == 3 and result.stop_reason == "no graspable fruit from any view"
    assert [a.cell for a in result.attempts] == [0, 1, 2]
    lines = [json.loads(x) for x in (tmp_path / "attempts.jsonl").read_text().splitlines()]
    assert len(lines) == 3 and all(x["placed"] for x in lines)
    assert states[-1] is State.DONE and State.EXECUTE_DISPOSE in states
    m = summarise(lines, 3)
    assert (
        m["clearance"] == 1.0 and m["success_rate"] == 1.0 and m["cycle_time_s"] == pytest.approx(2 + 3 + 3 + 1)
    )  # view, grasp, dispose, return


def test_each_attempt_says_where_its_wall_and_robot_time_went_state_by_state(tmp_path):
    class SlowSegmentation(ScriptedCell):
        def segment(self, obs):
            time.sleep(0.05)
            return super().segment(obs)

    result = make_loop(
        SlowSegmentation(fruit=1, views=("top", "side"), empty_views=("top",)), tmp_path / "attempts.jsonl"
    ).run()
    a = result.attempts[0]
    # Two views (the first shows nothing): both visits and both segmentations are counted.
    assert a.state_sim_s["go_to_view"] == pytest.approx(4.0)
    assert a.state_sim_s["execute_grasp"] + a.state_sim_s["execute_dispose"] == pytest.approx(6.0)
    assert a.state_sim_s["return"] == pytest.approx(1.0)
    assert sum(a.state_sim_s.values()) == pytest.approx(a.sim_time_s)
    assert 0.1 <= a.state_wall_s["segment"] < 0.5
    assert sum(a.state_wall_s.values()) <= a.wall_s + 0.0005 * len(a.state_wall_s)  # each rounded to 1 ms
    line = json.loads((tmp_path / "attempts.jsonl").read_text().splitlines()[0])
    assert line["state_wall_s"]["segment"] == pytest.approx(a.state_wall_s["segment"], abs=1e-3)


def test_each_attempt_times_its_frame_to_the_grasp_decision_stage_by_stage(tmp_path):
    """The frame the grasp was decided on: its age on the robot's clock (1.5 s here, stamped
    that long before the capture returned), then each stage's wall time up to the plan."""

    class StampedFrames(ScriptedCell):
        def capture(self):
            return SimpleNamespace(view=self.view, stamp=self.t - 1.5)

        def segment(self, obs):
            time.sleep(0.04)
            return [] if obs.view in self.empty_views else list(self.fruit)

        def plan_grasp(self, g):
            time.sleep(0.02)
            return super().plan_grasp(g)

    a = make_loop(StampedFrames(fruit=1), tmp_path / "attempts.jsonl").run().attempts[0]
    stages = a.frame_to_grasp_stages_ms
    assert set(stages) == {"frame_age", "segment", "detect_grid", "generate_grasps", "plan_grasp"}
    assert stages["frame_age"] == pytest.approx(1500.0)
    assert 40.0 <= stages["segment"] < 400.0 and 20.0 <= stages["plan_grasp"] < 400.0
    assert sum(stages.values()) <= a.frame_to_grasp_ms + 1.0 and a.frame_to_grasp_ms < 1500.0 + 800.0
    line = json.loads((tmp_path / "attempts.jsonl").read_text().splitlines()[0])
    assert line["frame_to_grasp_ms"] == pytest.approx(a.frame_to_grasp_ms)


def test_a_full_grid_or_the_placed_limit_stops_the_loop():
    assert make_loop(ScriptedCell(fruit=5, cells=2)).run().stop_reason == "the tray grid is full"
    r = make_loop(ScriptedCell(fruit=5), max_placed=2).run()
    assert r.placed == 2 and r.stop_reason == "2 fruit placed"


def test_an_infeasible_plan_moves_to_the_next_candidate():
    cell = ScriptedCell(fruit=1, infeasible={(0, 0), (0, 1)})
    r = make_loop(cell).run()
    assert r.placed == 1 and r.attempts[0].candidates_tried == 3 and r.attempts[0].grasp_score == pytest.approx(0.8)
    assert summarise([a.__dict__ for a in r.attempts], 1)["grasp_feasibility"] == pytest.approx(1 / 3)


def test_planner_calls_of_a_view_with_no_feasible_grasp_count_against_feasibility():
    cell = ScriptedCell(
        fruit=2, views=("top", "left"), infeasible_views={"top"}, infeasible={(1, 0), (1, 1), (1, 2)}
    )  # the second fruit: out of reach
    r = make_loop(cell).run()
    assert len(r.attempts) == 1 and r.stop_reason == "no graspable fruit from any view"
    a = r.attempts[0]
    assert a.view == "left" and a.candidates_tried == 1 and (a.planner_calls, a.planner_reached) == (4, 1)
    assert summarise([x.__dict__ for x in r.attempts], 1)["grasp_feasibility"] == pytest.approx(1 / 4)
    # The last cycle's calls (3 per view on the second fruit, none feasible) are reported apart.
    assert r.unattempted_planner_calls == 6
    m = summarise([x.__dict__ for x in r.attempts], 1, r.after_last())
    assert m["grasp_feasibility"] == pytest.approx(1 / 10)


class RefusingCell(ScriptedCell):
    """Its planner reaches every grasp but refuses some plans (a collision, a crooked approach)."""

    def __init__(self, refused, **kw):
        super().__init__(**kw)
        self.refused = set(refused)

    def plan_grasp(self, g):
        self.last_grasp_reached = True
        if g.payload in self.refused:
            return None
        return super().plan_grasp(g)


def test_plans_reached_but_refused_count_as_feasible_and_not_as_accepted():
    cell = RefusingCell(refused={(0, 0), (0, 1), (1, 0), (1, 1), (1, 2)}, fruit=2, views=("top",))
    r = make_loop(cell).run()
    assert len(r.attempts) == 1 and (r.attempts[0].planner_calls, r.attempts[0].planner_reached) == (3, 3)
    assert (r.unattempted_planner_calls, r.unattempted_planner_reached) == (3, 3)
    m = summarise([x.__dict__ for x in r.attempts], 2, r.after_last())
    assert m["grasp_feasibility"] == pytest.approx(6 / 6)  # SPEC: the planner reached all six
    assert m["grasp_plan_acceptance"] == pytest.approx(1 / 6)  # one plan was safe to execute


def test_views_that_cannot_be_used_end_the_loop_with_their_reasons_not_as_nothing_graspable():
    r = make_loop(ScriptedCell(fruit=2, views=("top", "left"), capture_failures=100)).run()
    assert r.attempts == [] and r.stop_reason.startswith("no view could be used")
    assert "top: capture: no frame since the motion ended" in r.stop_reason and "left: capture" in r.stop_reason


def test_a_weak_best_grasp_sends_the_loop_to_the_other_views_first_then_back_to_the_best():
    cell = ScriptedCell(fruit=1, views=("top", "left", "right"), view_scores={"top": 0.2, "left": 0.9})
    r = make_loop(cell, min_grasp_score=0.3).run()
    assert r.attempts[0].view == "left" and r.attempts[0].views_used == 2
    cell = ScriptedCell(fruit=1, views=("top", "left", "right"), view_scores={"top": 0.2, "left": 0.25, "right": 0.1})
    r = make_loop(cell, min_grasp_score=0.3).run()
    a = r.attempts[0]
    assert (a.view, a.views_used, a.grasp_score) == ("left", 4, pytest.approx(0.25))  # revisited: the best of three
    assert make_loop(ScriptedCell(fruit=1, view_scores={"top": 0.2})).run().attempts[0].views_used == 1  # no minimum


def test_nothing_graspable_in_one_view_tries_the_next():
    cell = ScriptedCell(fruit=1, views=("top", "left"), empty_views={"top"})
    r = make_loop(cell).run()
    assert r.placed == 1 and r.attempts[0].view == "left" and r.attempts[0].views_used == 2


def test_an_aborted_approach_is_logged_but_is_not_an_attempt():
    r = make_loop(ScriptedCell(fruit=2, abort_approach=1)).run()
    assert [(a.closed, a.placed) for a in r.attempts] == [(False, False), (True, True), (True, True)]
    assert "stale joint states" in r.attempts[0].reason
    m = summarise([a.__dict__ for a in r.attempts], 2)
    assert m["trials"] == 2 and m["success_rate"] == 1.0 and m["clearance"] == 1.0
    assert m["grasp_feasibility"] == 1.0  # the aborted plan was reached by the planner
    assert m["cycle_time_s"] == pytest.approx((9 + 9 + 6) / 2)  # the aborted cycle's time counts


def test_guarded_motions_stopped_by_contact_are_recorded_and_a_blocked_one_fails_as_blocked():
    class GuardedCell(ScriptedCell):
        """Fruit 0: the approach stops on contact close to the grasp, the fingers close; fruit 1:
        it stops far above (blocked), then on the next try its descent into the cell stops early."""

        def __init__(self):
            super().__init__(fruit=2)
            self.stops, self.tries = [], 0

        def execute(self, plan):
            if plan[0] == "grasp" and plan[1] == 1 and self.tries == 0:
                self.tries += 1
                self.stops.append("grasp")
                raise StepFailed("approach blocked by contact (10.4 N) 31 mm from the grasp: the gripper stays open")
            super().execute(plan)
            if plan[0] == "grasp" and plan[1] == 0 or plan[0] == "dispose" and self.holding == 1:
                self.stops.append(plan[0])

        def take_contact_stops(self):
            stops, self.stops = self.stops, []
            return stops

    r = make_loop(GuardedCell()).run()
    assert [(a.target, a.closed, a.placed, a.contact_stops) for a in r.attempts] == [
        (0, True, True, ["grasp"]),
        (1, False, False, ["grasp"]),
        (1, True, True, ["dispose"]),
    ]
    m = summarise([a.__dict__ for a in r.attempts], 2)
    assert m["contact_stops"] == {"grasp": 2, "dispose": 1}
    assert m["failures"]["blocked"] == 1 and m["attempts"] == 3 and m["success_per_attempt"] == pytest.approx(2 / 3)


def test_a_slip_during_disposal_is_a_drop_and_the_loop_goes_on():
    r = make_loop(ScriptedCell(fruit=3, slip_on={1})).run()
    assert [a.placed for a in r.attempts] == [True, False, True]
    assert r.attempts[1].dropped and r.attempts[1].reason == "dropped during disposal"
    assert summarise([a.__dict__ for a in r.attempts], 3)["clearance"] == pytest.approx(2 / 3)


def test_failed_and_hanging_steps_are_retried_within_their_limits():
    r = make_loop(ScriptedCell(fruit=1, capture_failures=2)).run()  # 2 retries allowed
    assert r.placed == 1
    limits = dict(DEFAULT_LIMITS)
    limits[State.CAPTURE] = StepLimits(0.2, 1)
    t0 = time.time()
    r = make_loop(ScriptedCell(fruit=1, hang_capture=1.0), limits=limits).run()
    assert r.placed == 1 and time.time() - t0 < 1.0  # the hung call was abandoned after 0.2 s
    r = make_loop(ScriptedCell(fruit=1, capture_failures=5)).run()
    assert r.placed == 0 and r.stop_reason == "no view could be used (top: capture: no frame since the motion ended)"


class OutageCell(ScriptedCell):
    """A cell whose segmentation node is down for `down_s` of wall time from the n-th
    segment call on; every motion is logged with its time."""

    def __init__(self, down_from_call=1, down_s=0.3, **kw):
        super().__init__(**kw)
        self.down_from_call, self.down_s = down_from_call, down_s
        self.segment_calls, self.down_window, self.motions = 0, None, []

    def segment(self, obs):
        self.segment_calls += 1
        now = time.time()
        if self.down_window is None and self.segment_calls > self.down_from_call:
            self.down_window = (now, now + self.down_s)
        if self.down_window and self.down_window[0] <= now < self.down_window[1]:
            raise DependencyDown("/fruitpack/segment is down")
        return super().segment(obs)

    def execute(self, plan):
        self.motions.append(time.time())
        super().execute(plan)


def test_a_dependency_down_is_waited_for_with_backoff_and_no_motion_meanwhile(tmp_path):
    cell, notes = OutageCell(fruit=3, down_from_call=1, down_s=0.4), []
    loop = make_loop(
        cell, tmp_path / "attempts.jsonl", backoff=Backoff(0.02, 0.1), on_state=lambda s, n: notes.append((s, n))
    )
    r = loop.run()
    # segment allows one retry only, yet an outage of 0.4 s (many tries) loses no fruit
    assert r.placed == 3 and r.stop_reason == "no graspable fruit from any view"
    waits = [n for s, n in notes if s is State.SEGMENT and n.startswith("waiting: /fruitpack/segment is down")]
    assert len(waits) >= 4, notes
    delays = [float(n.split("next try in ")[1].split(" s")[0]) for n in waits]
    assert delays[:5] == [0.02, 0.04, 0.08, 0.1, 0.1]  # doubling, capped
    assert any(n.startswith("resumed after") for s, n in notes if s is State.SEGMENT)
    start, end = cell.down_window
    assert not [t for t in cell.motions if start <= t < end], "a motion was commanded while segmentation was down"
    second = r.attempts[1]
    assert second.dependency_wait_s == pytest.approx(0.4, abs=0.15)
    assert second.dependency_waits == ["segment: /fruitpack/segment is down"]
    assert r.attempts[0].dependency_wait_s == 0.0 and r.attempts[2].dependency_waits == []
    lines = [json.loads(x) for x in (tmp_path / "attempts.jsonl").read_text().splitlines()]
    assert [x["index"] for x in lines] == [0, 1, 2] and lines[1]["dependency_wait_s"] > 0.25


def test_a_dependency_down_for_too_long_fails_the_step_with_its_reason_and_stop_ends_a_wait():
    cell = OutageCell(fruit=1, down_from_call=0, down_s=60.0)
    r = make_loop(cell, backoff=Backoff(0.02, 0.05), dependency_wait_s=0.2).run()
    assert r.placed == 0 and cell.motions == []
    assert r.stop_reason.startswith("no view could be used (top: segment: /fruitpack/segment is down (waited 0 s)")
    import threading

    cell = OutageCell(fruit=1, down_from_call=0, down_s=60.0)
    loop = make_loop(cell, backoff=Backoff(0.5, 0.5))
    threading.Timer(0.3, loop.stop).start()
    t0 = time.time()
    r = loop.run()
    assert time.time() - t0 < 0.45 and r.placed == 0 and cell.motions == []


def test_a_run_resumes_from_its_attempts_file(tmp_path):
    path = tmp_path / "attempts.jsonl"
    make_loop(ScriptedCell(fruit=5), path, max_placed=2).run()
    cell = ScriptedCell(fruit=3, cells=5)
    cell.free = [2, 3, 4]  # the tray as the first run left it
    r = make_loop(cell, path, max_placed=4).run()
    assert r.placed == 4 and [a.index for a in r.attempts] == [2, 3]
    assert len(path.read_text().splitlines()) == 4


def test_pause_holds_the_loop_before_its_next_state_and_resume_and_stop_work():
    import threading

    entered = []
    box = {}

    def on_attempt(a):
        if a.index == 0:
            box["loop"].pause()
            box["paused_at"] = time.time()

    loop = make_loop(
        ScriptedCell(fruit=3), on_state=lambda s, n: entered.append((time.time(), s)), on_attempt=on_attempt
    )
    box["loop"] = loop
    result = {}
    worker = threading.Thread(target=lambda: result.update(r=loop.run()))
    worker.start()
    time.sleep(0.4)
    assert worker.is_alive() and "paused_at" in box
    assert not [s for t, s in entered if t > box["paused_at"]]  # nothing happens while paused
    loop.resume()
    time.sleep(0.2)
    loop.stop()
    worker.join(timeout=5)
    assert not worker.is_alive()
    assert result["r"].placed >= 1 and result["r"].attempts[0].placed
    assert [s for t, s in entered if t > box["paused_at"]]  # it went on after the resume


def test_a_cell_the_dispose_cannot_reach_gives_way_to_the_next_free_one(tmp_path):
    """The planner refuses the dispose into the first free cell (the transfer would carry the
    fruit through a crate wall): the next free cell takes the fruit and is recorded."""
    cell = ScriptedCell(fruit=2, cells=4)
    refused = []

    def plan_dispose(c):
        if c == 0:
            refused.append(c)
            raise StepFailed("dispose into cell 0 infeasible: carried hits crate/wall_ymax at knot 56")
        return ("dispose", c)

    cell.plan_dispose = plan_dispose
    r = make_loop(cell, tmp_path / "attempts.jsonl", max_placed=2).run()
    assert r.placed == 2 and [a.cell for a in r.attempts] == [1, 2]
    assert refused == [0, 0]  # cell 0 asked for first each time: it stays free
    lines = [json.loads(line) for line in (tmp_path / "attempts.jsonl").read_text().splitlines()]
    assert [(a["placed"], a["cell"]) for a in lines] == [(True, 1), (True, 2)]


class NbvCell(ScriptedCell):
    """A cell whose next-best-view proposes views from a script; grasps exist only from `good`."""

    def __init__(self, proposals, good, fail_nbv=False, **kw):
        super().__init__(**kw)
        self.proposals, self.good, self.fail_nbv, self.asked, self.visits = list(proposals), set(good), fail_nbv, [], []

    def go_to_view(self, view):
        super().go_to_view(view)
        self.visits.append(view)

    def grasps(self, obs, seg):
        from fruitpack.loop.errors import NothingGraspable

        if self.view not in self.good:
            raise NothingGraspable("no grasp on any target")
        return super().grasps(obs, seg)

    def next_view(self, observation, segmentation, visited):
        self.asked.append(list(visited))
        if self.fail_nbv:
            raise StepFailed("next_best_view service down")
        if not self.proposals:
            return None
        return ViewPick(self.proposals.pop(0), "nbv_a", "gain", "scripted", {"nbv_a": 0.1, "nbv_b": 0.2})


def test_next_best_view_goes_before_the_predefined_views_and_is_bounded():
    cell = NbvCell(["nbv_a", "nbv_b", "nbv_c"], good={"nbv_b"}, fruit=1, views=("top", "near", "far"))
    r = make_loop(cell, max_nbv_views=2).run()
    assert r.placed == 1 and r.attempts[0].view == "nbv_b" and r.attempts[0].views_used == 3
    assert cell.visits[:3] == ["top", "nbv_a", "nbv_b"]
    assert cell.asked[:2] == [["top"], ["top", "nbv_a"]]
    # Both steps are in the attempt's record; the second chose other than the list's view.
    steps = r.attempts[0].nbv
    assert [s["view"] for s in steps] == ["nbv_a", "nbv_b"] and steps[1]["gains"] == {"nbv_a": 0.1, "nbv_b": 0.2}
    m = summarise([a.__dict__ for a in r.attempts], 1)
    assert (m["nbv_steps"], m["nbv_chose_other"], m["nbv_chose_other_share"]) == (2, 1, 0.5)
    assert m["nbv_chose_other_share_ci95"][0] < 0.5 < m["nbv_chose_other_share_ci95"][1]
    # Nothing graspable anywhere: two next-best views, then the predefined ones, each once.
    cell = NbvCell(["nbv_a", "near", "nbv_c"], good=set(), fruit=1, views=("top", "near", "far"))
    r = make_loop(cell, max_nbv_views=2).run()
    assert r.placed == 0 and r.stop_reason == "no graspable fruit from any view"
    assert cell.visits == ["top", "nbv_a", "near", "far"]
    # Steps of a cycle that led to no attempt are reported apart, and counted.
    assert [s["view"] for s in r.unattempted_nbv] == ["nbv_a", "near"]
    m = summarise([], 1, r.after_last())
    assert (m["nbv_steps"], m["nbv_chose_other"]) == (2, 1)


def test_a_failing_next_best_view_leaves_the_predefined_order():
    states = []
    cell = NbvCell([], good={"far"}, fail_nbv=True, fruit=1, views=("top", "near", "far"))
    r = make_loop(cell, on_state=lambda s, n: states.append((s, n))).run()
    assert r.placed == 1 and r.attempts[0].view == "far" and cell.visits[:3] == ["top", "near", "far"]
    assert any("next-best-view failed" in n for s, n in states)


def test_two_failures_in_a_row_end_a_vgn_round_and_count_across_a_resume(tmp_path):
    # Attempts 1 and 2 drop their fruit: the round ends after them, with fruit left.
    r = make_loop(ScriptedCell(fruit=5, slip_on={1, 2}), max_consecutive_failures=2).run()
    assert [a.placed for a in r.attempts] == [True, False, False]
    assert r.stop_reason == "2 failed attempts in a row"
    # One failure, then success, resets the count; without the rule the loop goes on.
    r = make_loop(ScriptedCell(fruit=4, slip_on={1, 3}), max_consecutive_failures=2).run()
    assert len(r.attempts) == 4 and r.stop_reason == "no graspable fruit from any view"
    path = tmp_path / "attempts.jsonl"
    path.write_text(
        "".join(json.dumps({"index": i, "placed": False, "closed": True, "cell": None}) + "\n" for i in range(2))
    )
    r = make_loop(ScriptedCell(fruit=3), path, max_consecutive_failures=2).run()
    assert r.attempts == [] and r.stop_reason == "2 failed attempts in a row"


def test_the_dependency_monitor_names_every_dependency_down_and_survives_a_failing_probe():
    from fruitpack.loop.health import Dependency, DependencyMonitor

    state = {"seg": None, "grid": "no publisher"}

    def broken():
        raise OSError("connection refused")

    m = DependencyMonitor(
        [
            Dependency("/fruitpack/segment", lambda: state["seg"]),
            Dependency("/grid_generator/Posearray_pub", lambda: state["grid"]),
            Dependency("/fruitpack/cloud", broken),
        ]
    )
    assert m.down(["/fruitpack/segment"]) == []
    with pytest.raises(DependencyDown) as err:
        m.require()
    assert str(err.value) == (
        "/grid_generator/Posearray_pub is down (no publisher); "
        "/fruitpack/cloud is down (probe failed: connection refused)"
    )
    m.require(["/fruitpack/segment"])  # only the named ones
    state["grid"] = None
    assert [name for name, _ in m.down()] == ["/fruitpack/cloud"]


class ControllerOutageCell(ScriptedCell):
    """The first grasp execution finds a dependency down (nothing commanded)."""

    def __init__(self, **kw):
        super().__init__(**kw)
        self.outage, self.executed = True, []

    def execute(self, plan):
        if plan[0] == "grasp" and self.outage:
            self.outage = False
            raise DependencyDown("/fruitpack/segment is down")
        self.executed.append(plan)
        super().execute(plan)


def test_a_grasp_plan_from_before_an_outage_is_not_executed_after_it():
    cell = ControllerOutageCell(fruit=1)
    r = make_loop(cell, backoff=Backoff(0.01, 0.01)).run()
    first = r.attempts[0]
    assert not first.closed and first.reason.startswith("execute_grasp: not run, planned before the outage")
    assert first.dependency_waits == ["execute_grasp: /fruitpack/segment is down"]
    assert r.placed == 1 and r.attempts[1].placed  # the next cycle planned anew and placed it
    assert [p[0] for p in cell.executed] == ["grasp", "dispose"]


class StrandedCell(ScriptedCell):
    """No view is reachable from where the arm starts; from the recovery view they all are."""

    def __init__(self, recovery_view="tray", stranded=True, **kw):
        super().__init__(**kw)
        self.recovery_view = recovery_view
        self.stranded = stranded
        self.moves = []

    def go_to_view(self, view):
        self.moves.append(view)
        if view == self.recovery_view:
            self.stranded = False
        elif self.stranded:
            raise StepFailed(f"view {view} not reachable: final position error 18.4 mm exceeds 1 mm")
        super().go_to_view(view)


def test_no_view_reachable_from_where_the_arm_is_sends_it_to_the_recovery_view_and_the_views_again():
    cell = StrandedCell(fruit=1, views=("top", "left"))
    r = make_loop(cell).run()
    assert r.placed == 1 and r.attempts[0].view == "top" and r.attempts[0].views_used == 1
    # each motion is tried twice (DEFAULT_LIMITS); then the recovery view and the views from there
    # (top for the attempt, top again after the return, then left: nothing left to pick)
    assert cell.moves == ["top", "top", "left", "left", "tray", "top", "top", "left"]


def test_without_a_recovery_view_or_when_it_fails_too_the_loop_ends_with_every_reason():
    r = make_loop(StrandedCell(recovery_view=None, fruit=1, views=("top", "left"))).run()
    assert r.placed == 0 and r.stop_reason.startswith("no view could be used (top: go_to_view: view top not reachable")
    cell = StrandedCell(fruit=1, views=("top",))
    cell.go_to_view = lambda view: (_ for _ in ()).throw(StepFailed(f"view {view} not reachable"))
    r = make_loop(cell).run()
    assert r.placed == 0 and "nor the tray view (go_to_view: view tray not reachable)" in r.stop_reason


def test_views_that_fail_after_the_motion_do_not_send_the_arm_to_the_recovery_view():
    cell = StrandedCell(fruit=2, views=("top",), stranded=False, capture_failures=100)
    r = make_loop(cell).run()
    assert r.placed == 0 and "tray" not in cell.moves and "capture: no frame" in r.stop_reason


class WallCell(ScriptedCell):
    """Fruit `against` lie against a crate wall: no grasp on them until a nudge rolls one out."""

    def __init__(self, against=(), nudge_fails=False, **kw):
        super().__init__(**kw)
        self.against = list(against)
        self.nudge_fails = nudge_fails
        self.nudged = []
        self.earlier = []  # per plan_nudge call, the fruit of the cycle's earlier nudges

    def grasps(self, obs, seg):
        free = [f for f in seg if f not in self.against]
        return super().grasps(obs, free) if free else []

    def plan_nudge(self, obs, seg, earlier):
        self.earlier.append([plan[1] for plan in earlier])
        candidates = [f for f in seg if f in self.against]
        return ("nudge", candidates[0]) if candidates else None

    def execute(self, plan):
        if plan[0] == "nudge":
            self.t += 5.0
            if self.nudge_fails:
                raise StepFailed("push trajectory not executed: stale joint states")
            self.against.remove(plan[1])
            self.nudged.append(plan[1])
            return
        super().execute(plan)


def test_fruit_against_the_walls_are_nudged_out_one_by_one_and_then_picked(tmp_path):
    cell = WallCell(fruit=3, against=(1, 2))
    states = []
    result = make_loop(
        cell, tmp_path / "attempts.jsonl", max_nudges=2, on_state=lambda s, n: states.append((s, n))
    ).run()
    assert result.placed == 3 and cell.nudged == [1, 2]
    assert cell.earlier == [[], [], []]  # each nudge opened a new cycle: none earlier in it
    assert [a.nudges for a in result.attempts] == [0, 1, 1]
    assert result.attempts[1].state_sim_s["nudge"] == pytest.approx(5.0)  # the nudge's time is the next attempt's
    assert (State.PLAN_NUDGE, "nothing to nudge") in states  # the empty crate: nothing left to nudge
    lines = [json.loads(x) for x in (tmp_path / "attempts.jsonl").read_text().splitlines()]
    assert summarise(lines, 3)["nudges"] == 2 and summarise(lines, 3)["clearance"] == 1.0
    before_nudges = [{k: v for k, v in line.items() if k != "nudges"} for line in lines]
    assert summarise(before_nudges, 3)["nudges"] is None  # logged by a loop without nudges: unknown, not 0


def test_without_nudges_fruit_against_the_walls_are_left(tmp_path):
    cell = WallCell(fruit=3, against=(1, 2))
    result = make_loop(cell, tmp_path / "attempts.jsonl", max_nudges=0).run()
    assert result.placed == 1 and cell.nudged == [] and result.stop_reason == "no graspable fruit from any view"


def test_nudges_are_bounded_per_cycle_and_a_failed_nudge_ends_the_loop_with_the_reason():
    class Stubborn(WallCell):
        def execute(self, plan):
            if plan[0] == "nudge":
                self.t += 5.0
                self.nudged.append(plan[1])  # the fruit stays where it was
                return
            super().execute(plan)

    cell = Stubborn(fruit=2, against=(1,))
    result = make_loop(cell, max_nudges=2).run()
    assert result.placed == 1 and cell.nudged == [1, 1]
    # The second plan knows the cycle's first nudge (to push the fruit another way).
    assert cell.earlier == [[], [1]]
    assert result.stop_reason == "no graspable fruit from any view (2 nudges before)"

    failing = WallCell(fruit=2, against=(1,), nudge_fails=True)
    states = []
    result = make_loop(failing, max_nudges=2, on_state=lambda s, n: states.append((s, n))).run()
    assert result.placed == 1 and result.stop_reason == (
        "no graspable fruit from any view; the nudge failed (nudge: push trajectory not executed: stale joint states)"
    )
    assert any(s is State.NUDGE and "stale joint states" in n for s, n in states)


def test_weak_grasps_wait_for_the_nudges_and_are_taken_when_nothing_is_left_to_nudge():
    class WeakAtTheWall(WallCell):
        """Fruit against the wall have a weak grasp (0.1) until nudged."""

        def grasps(self, obs, seg):
            strong = [f for f in seg if f not in self.against]
            if strong:
                return ScriptedCell.grasps(self, obs, strong)
            return [Grasp(f, 0.1, (f, 0)) for f in seg[:1]]

    cell = WeakAtTheWall(fruit=2, against=(1,), views=("top", "left"))
    result = make_loop(cell, min_grasp_score=0.3, max_nudges=2).run()
    assert cell.nudged == [1] and result.placed == 2
    assert [(a.nudges, a.grasp_score) for a in result.attempts] == [(0, 1.0), (1, 1.0)]  # nudged, then a good grasp
    assert result.attempts[1].views_used == 3  # top and left before the nudge, top after it

    # Nothing to nudge: the best weak grasp is taken as without nudges, every view counted.
    cell = ScriptedCell(fruit=1, views=("top", "left", "right"), view_scores={"top": 0.2, "left": 0.25, "right": 0.1})
    a = make_loop(cell, min_grasp_score=0.3, max_nudges=2).run().attempts[0]
    assert (a.view, a.views_used, a.grasp_score, a.nudges) == ("left", 4, pytest.approx(0.25), 0)


def test_a_cell_whose_dispose_stopped_on_the_way_is_not_used_again(tmp_path):
    """A reflex ends the dispose over its cell and the fingers open there: the fruit may lie in
    that cell, so the next dispose goes to another (on a field scene the loop pressed fruit into
    an occupied cell eight times running)."""
    from fruitpack.loop.errors import ReflexStop

    class StoppedOnce(ScriptedCell):
        stopped = False

        def execute(self, plan):
            if plan[0] == "dispose" and not self.stopped:
                self.stopped = True
                self.fruit.remove(self.holding)  # let go over cell 0 when the fingers open
                raise ReflexStop("collision reflex (cartesian_reflex) during the dispose trajectory; recovered")
            super().execute(plan)

    result = make_loop(StoppedOnce(fruit=3), tmp_path / "attempts.jsonl").run()
    first, *rest = result.attempts
    assert not first.placed and first.cell_tried == 0 and "collision reflex" in first.reason
    assert [a.cell for a in rest] == [1, 2] and result.placed == 2


class ReflexOnFruit0(ScriptedCell):
    """Every approach to fruit 0 trips the collision reflex; each fruit's grasps lie within 1 cm
    of its centre, the fruit 10 cm apart."""

    def grasps(self, obs, seg):
        return [Grasp(f, 1.0 - 0.1 * f - 0.01 * r, (f, r), (0.1 * f, 0.005 * r, 0.05)) for f in seg for r in range(3)]

    def execute(self, plan):
        from fruitpack.loop.errors import ReflexStop

        if plan[0] == "grasp" and plan[1] == 0:
            self.t += 1.0
            raise ReflexStop("collision reflex (cartesian_reflex) during the grasp trajectory; recovered")
        super().execute(plan)


def test_a_spot_whose_approaches_trip_the_reflex_twice_is_left_for_the_other_fruit(tmp_path):
    """On a field scene one grasp on one fruit was approached 13 times, each a reflex: with
    approach_retries 2 the loop leaves that spot after two and picks the others."""
    path = tmp_path / "attempts.jsonl"
    result = make_loop(ReflexOnFruit0(fruit=3), path, approach_retries=2).run()
    reasons = [(a.target, a.closed, a.placed) for a in result.attempts]
    assert reasons == [(0, False, False), (0, False, False), (1, True, True), (2, True, True)]
    assert result.placed == 2 and result.stop_reason == "no graspable fruit from any view"
    assert result.attempts[0].grasp_position == [0.0, 0.0, 0.05]
    m = summarise([json.loads(x) for x in path.read_text().splitlines()], 3)
    assert m["attempts"] == 4 and m["reflexes"] == 2
    # A resumed run remembers the spots: nothing more is tried on fruit 0.
    again = make_loop(ReflexOnFruit0(fruit=1), path, approach_retries=2).run()
    assert again.attempts == [] and again.stop_reason == "no graspable fruit from any view"
    # With one retry allowed, one reflex; the spot counts grasps within failed_spot_radius (2 cm).
    one = make_loop(ReflexOnFruit0(fruit=3), tmp_path / "one.jsonl", approach_retries=1).run()
    assert [a.target for a in one.attempts] == [0, 1, 2]


class RetunedCell(ScriptedCell):
    """Asks for a minimum score of 0.6 while it places the first fruit, and records when the
    loop hands it new settings."""

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.loop, self.retuned_at = None, []

    def open_gripper(self):
        if self.attempt == 0:
            self.loop.retune(SimpleNamespace(rules=dataclasses.replace(TEST_RULES, min_grasp_score=0.6)))
        super().open_gripper()

    def go_to_view(self, view):
        self.calls.append(("view", view))
        super().go_to_view(view)

    def retune(self, settings):
        self.retuned_at.append(len(self.calls))


def test_settings_retuned_during_a_cycle_apply_from_the_next_one():
    # top's best grasp scores 0.5, side's 0.8: with no minimum the first view is taken, with 0.6
    # the loop looks from the side first.
    cell = RetunedCell(fruit=3, views=("top", "side"), view_scores={"top": 0.5, "side": 0.8})
    loop = cell.loop = make_loop(cell)
    result = loop.run()
    assert [a.view for a in result.attempts] == ["top", "side", "side"]
    assert loop.rules.min_grasp_score == 0.6
    # handed over once, after the first cycle's calls and before the second's first view
    first_cycle = [i for i, c in enumerate(cell.calls) if c == ("view", "top")][0]
    assert len(cell.retuned_at) == 1 and cell.retuned_at[0] > first_cycle
    assert cell.calls[cell.retuned_at[0]][0] == "view"


def test_in_step_mode_every_motion_waits_for_the_operators_go(tmp_path):
    """A first pick on a new cell: the loop announces each motion and runs it only on step();
    nothing else waits. One apple: its view, approach, close, dispose, open, return, and the view
    of the next cycle, which finds nothing."""
    import threading

    notes = []
    loop = make_loop(ScriptedCell(fruit=1), tmp_path / "attempts.jsonl", on_state=lambda s, n: notes.append((s, n)))
    loop.set_step_mode(True)
    done = []
    worker = threading.Thread(target=lambda: done.append(loop.run()), daemon=True)
    worker.start()
    gone = 0
    for _ in range(40):
        time.sleep(0.05)
        waiting = [s for s, n in notes if n == "step mode: waiting for the operator's go"]
        if len(waiting) > gone:
            gone += 1
            loop.step()
        if done:
            break
    worker.join(timeout=5)
    assert done and done[0].placed == 1, notes
    waited = [s for s, n in notes if n == "step mode: waiting for the operator's go"]
    assert waited[:6] == [
        State.GO_TO_VIEW,
        State.EXECUTE_GRASP,
        State.CLOSE,
        State.EXECUTE_DISPOSE,
        State.OPEN,
        State.RETURN,
    ]
    assert State.SEGMENT not in waited and State.PLAN_GRASP not in waited
