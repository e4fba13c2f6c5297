"""SPEC's metrics of a picking run from its attempts.jsonl lines, with honest denominators.

An attempts.jsonl line is an *attempt* (SPEC additions): a fruit the loop committed to, its hand
moved towards a chosen grasp, whatever happened next. A *trial* is an attempt whose gripper
closed on the target (the thesis's attempt). Each attempt ends in one outcome: `placed`,
`rejected` (graded a reject, or not gradable, and let go in the reject area) or one failure
reason, so `failures` plus the placed and rejected counts add up to `attempts`. Every rate carries its
Wilson 95 % interval as `<rate>_ci95`."""

from __future__ import annotations

from collections import Counter
from collections.abc import Mapping, Sequence

from fruitpack.stats import wilson_interval

# Failure reasons every summary lists (0 where none happened), SPEC additions.
FAILURES = (
    "reflex",
    "blocked",
    "approach_failed",
    "empty_close",
    "dropped",
    "slipped",  # caught slipping in the carry and carried back to the crate (a fall is `dropped`)
    "not_disposed",
    "missed_cell",
)


def outcome(line: dict) -> str:
    """`placed` or the failure reason of one attempts.jsonl line. A line may carry its own
    `failure` (the loop writes it); older lines are classified from their flags and reason."""
    if line.get("failure"):
        return str(line["failure"])
    if line["placed"]:
        return "placed"
    if line.get("rejected"):
        return "rejected"
    reason = str(line.get("reason", ""))
    if "reflex" in reason:
        return "reflex"
    if not line.get("closed", True):
        return "blocked" if "blocked" in reason else "approach_failed"
    if not line["held"]:
        return "empty_close"
    if line["dropped"]:
        return "dropped"
    if "slipped in the carry" in reason:
        return "slipped"
    return "not_disposed"  # held, but no dispose was planned or it did not run


def _ratio(k: float, n: float) -> float:
    return k / n if n else 0.0


# States in which the arm stands still while the cell computes or waits for a frame (SPEC's
# idle_share); the rest move the arm or the fingers.
IDLE_STATES = (
    "capture",
    "segment",
    "detect_grid",
    "generate_grasps",
    "next_best_view",
    "plan_grasp",
    "check_held",
    "plan_dispose",
    "plan_reject",
    "plan_nudge",
)
BOOTSTRAP_RESAMPLES = 2000


def throughput(lines: Sequence[dict], placed: float | None = None) -> dict:
    """SPEC's throughput figures from attempts.jsonl lines: `placed_per_minute` on the robot's
    clock (placed over the attempts' cycle time) with a 95 % percentile-bootstrap interval over
    attempts (fixed generator: the same lines give the same interval), `idle_share` (robot time
    in IDLE_STATES over all of it), `frame_to_grasp_ms` (median over attempts). `placed`: a count
    other than the lines' own (the sim's truth), the interval scaled with it."""
    import numpy as np

    sim = np.array([float(a["sim_time_s"]) for a in lines])
    done = np.array([float(bool(a["placed"])) for a in lines])
    total = float(sim.sum())
    out = {"placed_per_minute": None, "placed_per_minute_ci95": None, "idle_share": None, "frame_to_grasp_ms": None}
    if total > 0:
        scale = 1.0 if placed is None or not done.sum() else float(placed) / float(done.sum())
        out["placed_per_minute"] = 60.0 * scale * float(done.sum()) / total
        rng = np.random.default_rng(0)
        picks = rng.integers(0, len(lines), size=(BOOTSTRAP_RESAMPLES, len(lines)))
        rates = 60.0 * scale * done[picks].sum(axis=1) / np.maximum(sim[picks].sum(axis=1), 1e-9)
        out["placed_per_minute_ci95"] = [float(np.percentile(rates, 2.5)), float(np.percentile(rates, 97.5))]
        timed = [a for a in lines if a.get("state_sim_s")]
        if timed:
            idle = sum(v for a in timed for k, v in a["state_sim_s"].items() if k in IDLE_STATES)
            out["idle_share"] = idle / sum(sum(a["state_sim_s"].values()) for a in timed)
    f2g = [a["frame_to_grasp_ms"] for a in lines if a.get("frame_to_grasp_ms") is not None]
    if f2g:
        out["frame_to_grasp_ms"] = float(np.median(f2g))
    return out


def add_intervals(m: dict) -> dict:
    """The Wilson 95 % interval of every rate of a summary, from the counts beside it. The
    numerators are the ones the rates were computed from (the sim's truth where there is one)."""
    placed = m.get("placed_in_cells", m["placed"])
    counts = {
        "success_rate": (min(placed, m["trials"]), m["trials"]),
        "success_per_attempt": (min(placed, m["attempts"]), m["attempts"]),
        "clearance": (min(placed, m["fruit_present"]), m["fruit_present"]),
        "grasp_feasibility": (m["planner_reached"], m["planner_calls"]),
        "grasp_plan_acceptance": (min(m["attempts"], m["planner_calls"]), m["planner_calls"]),
    }
    if "nbv_chose_other" in m:
        counts["nbv_chose_other_share"] = (m["nbv_chose_other"], m["nbv_named"])
    for key, (k, n) in counts.items():
        m[f"{key}_ci95"] = wilson_interval(k, n)
    return m


def unattempted(summaries: Sequence[Mapping]) -> dict:
    """What the loops of these summaries (or LoopResults' dicts) did after their last attempt:
    planner calls, of them reached, next-best-view steps (the summary keys, summed)."""
    return {
        "unattempted_planner_calls": sum(s.get("unattempted_planner_calls", 0) for s in summaries),
        "unattempted_planner_reached": sum(s.get("unattempted_planner_reached", 0) for s in summaries),
        "unattempted_nbv": [step for s in summaries for step in s.get("unattempted_nbv", [])],
    }


def summarise(attempts: Sequence[dict], fruit_present: int, after_last: Mapping | None = None) -> dict:
    """SPEC's metrics from attempts.jsonl lines. `trials` are the lines whose gripper closed;
    lines whose approach failed count as attempts and towards grasp_feasibility (their plan
    was reached), which also counts the planner calls after the last line, which led to none
    (`after_last`, as `unattempted` gives it; next-best-view steps likewise).
    `grasp_feasibility` is SPEC's (grasps the planner reached, over grasps sent);
    `grasp_plan_acceptance` is the share the planner also found collision-free and straight on
    the approach: one plan per line, the one executed. `placed` is the loop's own count; where
    the sim's truth is known, `with_truth` makes the rates count the fruit found in cells."""
    lines = list(attempts)
    u = unattempted([after_last or {}])
    trials = [a for a in lines if a.get("closed", True)]
    n = len(trials)
    placed = sum(a["placed"] for a in lines)
    sent = sum(a.get("planner_calls", a["candidates_tried"]) for a in lines) + u["unattempted_planner_calls"]
    reached = sum(a.get("planner_reached", 1) for a in lines) + u["unattempted_planner_reached"]
    nbv = [step for a in lines for step in a.get("nbv", [])] + u["unattempted_nbv"]
    named = [step for step in nbv if step.get("list_view")]
    other = sum(step["view"] != step["list_view"] for step in named)
    outcomes = Counter(outcome(a) for a in lines)
    failures = {r: outcomes.get(r, 0) for r in FAILURES}
    failures.update({r: c for r, c in outcomes.items() if r not in ("placed", "rejected") and r not in failures})
    m = {
        "attempts": len(lines),
        "trials": n,
        "placed": placed,
        "rejected": outcomes.get("rejected", 0),  # let go in the reject area (the loop's count)
        "dropped": sum(a["dropped"] for a in trials),
        "success_rate": _ratio(placed, n),
        "success_per_attempt": _ratio(placed, len(lines)),
        "clearance": _ratio(placed, fruit_present),
        "fruit_present": fruit_present,
        "failures": failures,
        "reflexes": failures["reflex"],
        "planner_calls": sent,
        "planner_reached": reached,
        "grasp_feasibility": _ratio(reached, sent),
        "grasp_plan_acceptance": _ratio(len(lines), sent),
        "views_per_grasp": sum(a["views_used"] for a in trials) / n if n else 0.0,
        "cycle_time_s": sum(a["sim_time_s"] for a in lines) / placed if placed else None,
        "wall_per_attempt_s": sum(a["wall_s"] for a in trials) / n if n else None,
        "perception_latency_ms": sum(a.get("perception_ms", 0.0) for a in lines) / len(lines) if lines else None,
        # Nudges followed by an attempt; None for attempts logged before the loop had nudges.
        "nudges": sum(a.get("nudges", 0) for a in lines) if any("nudges" in a for a in lines) else None,
        # Next-best-view steps, and the share whose view differs from the one the candidates'
        # predefined order would have taken (of the steps that name it).
        "nbv_steps": len(nbv),
        "nbv_chose_other_share": _ratio(other, len(named)),
        "nbv_chose_other": other,
        "nbv_named": len(named),
        # Guarded motions that ended on contact, by kind (the approach, the descent into a cell).
        "contact_stops": dict(Counter(k for a in lines for k in a.get("contact_stops", []))),
        **throughput(lines),
    }
    return add_intervals(m)


def with_truth(m: dict, placed_in_cells: int, lines: Sequence[dict] | None = None) -> dict:
    """The rates of a summary counted with the sim's truth: a fruit is placed when the sim finds
    it in a tray cell. Fruit the loop reported placed that are in no cell are `missed_cell`
    failures (taken from the loop's placed count, so the outcomes still add up to attempts)."""
    m["placed_in_cells"] = placed_in_cells
    missed = max(0, m["placed"] - placed_in_cells)
    m["failures"]["missed_cell"] = m["failures"].get("missed_cell", 0) + missed
    m["success_rate"] = _ratio(min(placed_in_cells, m["trials"]), m["trials"])
    m["success_per_attempt"] = _ratio(min(placed_in_cells, m["attempts"]), m["attempts"])
    m["clearance"] = _ratio(placed_in_cells, m["fruit_present"])
    if lines is not None:  # the throughput of the fruit in cells
        m.update(throughput(lines, placed_in_cells))
    return add_intervals(m)


DAMAGE_COUNTS = ("fruit_left_crate", "impact_episodes", "bruise_events", "bruised_placed")


def damage_counts(fruit: Sequence[dict]) -> dict:
    """The damage counts of one scene from the sim's final truth of each fruit (the episode
    recorder's truth.jsonl, with the damage the simulation recorded): additive over scenes,
    except the largest grip force (a maximum) and the impacts' energies over their bruise
    thresholds (concatenated)."""
    left = [f for f in fruit if f.get("left_crate")]
    return {
        "fruit_left_crate": len(left),
        "impact_episodes": sum(len(f["impacts"]) for f in left),
        "bruise_events": sum(int(f["bruise_events"]) for f in fruit),
        "bruised_placed": sum(f["location"] == "tray" and int(f["bruise_events"]) > 0 for f in fruit),
        "max_grip_force_n": max((float(f["max_grip_force"]) for f in fruit), default=0.0),
        "impact_energy_ratio": [
            i["energy"] / f["bruise_energy"] for f in left for i in f["impacts"] if f["bruise_energy"] > 0
        ],
    }


def merge_damage(parts: Sequence[dict]) -> dict:
    out = {k: sum(p.get(k, 0) for p in parts) for k in DAMAGE_COUNTS}
    out["max_grip_force_n"] = max((p.get("max_grip_force_n", 0.0) for p in parts), default=0.0)
    out["impact_energy_ratio"] = [r for p in parts for r in p.get("impact_energy_ratio", [])]
    return out


def with_damage(m: dict, counts: dict) -> dict:
    """SPEC's damage figures on a summary that has `placed_in_cells`: `impacts` = impact episodes
    per fruit that left the crate, `bruise_share` = placed fruit with a bruise event / placed
    fruit (the share of the packed tray that is bruised), with its Wilson interval."""
    m.update(counts)
    left = counts["fruit_left_crate"]
    m["impacts"] = counts["impact_episodes"] / left if left else None  # no fruit out: no rate
    placed = m["placed_in_cells"]
    bruised = min(counts["bruised_placed"], placed)
    m["bruise_share"] = bruised / placed if placed else None
    m["bruise_share_ci95"] = wilson_interval(bruised, placed)
    return m
