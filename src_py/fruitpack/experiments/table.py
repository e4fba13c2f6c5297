"""`fruitpack experiment --table`: the layout of the thesis's Table 5.1, each row an experiment
(for the grasp network and the geometric baseline), next to the thesis's own figures, in
DIR/report.md. Every row resumes, so the table can be run in parts."""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Dict, List, Optional, Sequence

from fruitpack.experiments.report import rate_text
from fruitpack.experiments.runner import Experiment, ExperimentSpec, GRASPS
from fruitpack.loop.episode import run_episode


@dataclass(frozen=True)
class TableRow:
    name: str
    fruit: str
    scenes: int
    count: int
    modified_score: bool
    thesis: Dict[str, float]  # the thesis's success rate, clearance, grasp feasibility (Table 5.1)

    def slug(self) -> str:
        return self.name.replace(" ", "_")


THESIS_TABLE = [
    TableRow("apple", "apple", 8, 15, True, {"success_rate": 0.817, "clearance": 0.92, "grasp_feasibility": 0.93}),
    TableRow("orange", "orange", 3, 14, True, {"success_rate": 0.77, "clearance": 0.85, "grasp_feasibility": 0.92}),
    TableRow("banana", "banana", 3, 4, True, {"success_rate": 0.27, "clearance": 0.77, "grasp_feasibility": 0.90}),
    TableRow("apple without modified score", "apple", 3, 15, False,
             {"success_rate": 0.79, "clearance": 0.93, "grasp_feasibility": 0.91}),
]
QUICK_COUNT = 5  # --quick: one scene a row, at most this many fruit


def table_rows(quick: bool) -> List[TableRow]:
    if not quick:
        return list(THESIS_TABLE)
    return [TableRow(r.name, r.fruit, 1, min(r.count, QUICK_COUNT), r.modified_score, r.thesis) for r in THESIS_TABLE]


def thesis_layout(name: str) -> str:
    r = next(r for r in THESIS_TABLE if r.name == name)
    return f"{r.scenes} scenes of {r.count}"


def run_table(out: Path, quick: bool = False, seed: int = 0, grasps: Sequence[str] = GRASPS, jobs: int = 1,
              episode=run_episode, on_attempt=None, progress: bool = True,
              minutes_per_scene: float = 30.0, report_only: bool = False) -> Dict:
    """Every row, resumed; report_only: run nothing, the table of the scenes finished so far
    (a table run in parts, or one still going in another process)."""
    out = Path(out)
    results = []
    for grasp in grasps:
        for row in table_rows(quick):
            spec = ExperimentSpec(fruit=row.fruit, scenes=row.scenes, count=row.count, seed=seed, grasp=grasp,
                                  modified_score=row.modified_score, minutes_per_scene=minutes_per_scene)
            experiment = Experiment(spec, out / f"{grasp}_{row.slug()}", episode, on_attempt, progress)
            summary = experiment.report_finished() if report_only else experiment.run(resume=True, jobs=jobs)
            results.append((row, grasp, summary))
    table = {"quick": quick, "seed": seed, "rows": [
        {"row": row.name, "grasp": grasp, "scenes": row.scenes, "count": row.count, "thesis": row.thesis,
         **{k: s.get(k) for k in ROW_KEYS}}
        for row, grasp, s in results]}
    table["trials"], table["wall_per_attempt_s"] = table_wall_per_attempt(table["rows"])
    (out / "table.json").write_text(json.dumps(table, indent=1) + "\n")
    (out / "report.md").write_text(table_markdown(table))
    return table


RATES = ("success_per_attempt", "success_rate", "clearance", "grasp_feasibility", "grasp_plan_acceptance")
ROW_KEYS = ("attempts", "trials", "placed", "placed_in_cells", *RATES, *(f"{k}_ci95" for k in RATES), "failures",
            "reflexes", "wall_per_attempt_s", "wall_s", "scenes_finished", "bruise_events", "nudges", "code")


def _pct(v: Optional[float]) -> str:
    return "-" if v is None else f"{v:.1%}"


def _nudges(row: Dict) -> str:
    """The row's nudges; '-' where its scenes ran on code before nudges (no attempt has the field)."""
    return "-" if not row.get("scenes_finished") or row.get("nudges") is None else str(row["nudges"])


def table_markdown(table: Dict) -> str:
    lines = ["# The thesis's Table 5.1 in simulation" + (" (quick: one scene a row)" if table["quick"] else ""), "",
             "Each row: scenes of `count` fruit from seed "
             f"{table['seed']} on, through sim.launch (the full ROS pipeline, headless). The thesis's "
             "figures are from its real Panda; the simulation's are not the same test, so compare "
             "with care. Each row's own report is in its folder.", "",
             "Feasibility is SPEC's and the thesis's: grasps the planner reached (final error under "
             "1 mm) over grasps sent. Plans accepted: of those sent, plans the planner also found "
             "collision-free with a straight approach, the ones the loop executes.", "",
             "Nudges: fruit the loop rolled off a crate wall with the closed fingers when no view gave "
             "a grasp (loop.max_nudges), each followed by an attempt; '-' for rows run before there were nudges.", "",
             "Rates with their Wilson 95 % intervals. Success per attempt counts every fruit the loop "
             "committed to (the hand moved towards its grasp), blocked approaches and reflexes included; "
             "success per trial only those where the gripper closed (the thesis's rate).", "",
             "| row | grasps | attempts | trials | success per attempt | success per trial | clearance | feasibility | plans accepted | nudges | wall s / attempt | thesis: trials | success | clearance | feasibility |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in table["rows"]:
        t = r["thesis"]
        wall = "-" if r["wall_per_attempt_s"] is None else f"{r['wall_per_attempt_s']:.1f}"
        ran = bool(r["scenes_finished"])  # a row not run yet has no rates, not zero ones
        rates = [rate_text(r, k) if ran else "-" for k in RATES]  # rows logged before intervals show none
        attempts = "-" if r.get("attempts") is None else r["attempts"]
        lines.append(f"| {r['row']} | {r['grasp']} | {attempts} | {r['trials']} ({r['scenes_finished']} of {r['scenes']} "
                     f"scenes of {r['count']}) | " + " | ".join(rates) + f" | {_nudges(r)} | {wall} | "
                     f"{thesis_layout(r['row'])} | "
                     f"{_pct(t['success_rate'])} | {_pct(t['clearance'])} | {_pct(t['grasp_feasibility'])} |")
    code = sorted({c for r in table["rows"] for c in (r.get("code") or [])})
    if code:
        lines += ["", "Code the finished scenes ran on: " + ", ".join(f"`{c}`" for c in code) + "."]
    return "\n".join(lines + ablation_lines(table["rows"])) + "\n"


ABLATION_METRICS = ("success_rate", "clearance", "grasp_feasibility", "grasp_plan_acceptance")


def _ran(rows: List[Dict], name: str, grasp: str) -> Optional[Dict]:
    return next((r for r in rows if r["row"] == name and r["grasp"] == grasp and r["scenes_finished"]), None)


def ablation_lines(rows: List[Dict]) -> List[str]:
    """What each ablation changed, row against row (percentage points; wall s an attempt), and
    the wall time per attempt over every trial run so far."""
    pairs = [(f"{name}: network - geometric", _ran(rows, name, "network"), _ran(rows, name, "geometric"))
             for name in dict.fromkeys(r["row"] for r in rows)]
    pairs += [(f"{grasp}: modified score - without", _ran(rows, "apple", grasp),
               _ran(rows, "apple without modified score", grasp)) for grasp in dict.fromkeys(r["grasp"] for r in rows)]
    out = ["", "## What each ablation changed", "",
           "Row minus row, in percentage points (wall time in s an attempt); only rows with a finished scene.", "",
           "| comparison | success | clearance | feasibility | plans accepted | wall s / attempt |",
           "|---|---|---|---|---|---|"]
    for label, a, b in pairs:
        if a is None or b is None:
            continue
        diffs = [f"{100.0 * ((a.get(k) or 0.0) - (b.get(k) or 0.0)):+.1f}" for k in ABLATION_METRICS]
        wall = ("-" if a["wall_per_attempt_s"] is None or b["wall_per_attempt_s"] is None
                else f"{a['wall_per_attempt_s'] - b['wall_per_attempt_s']:+.1f}")
        out.append(f"| {label} | " + " | ".join(diffs) + f" | {wall} |")
    trials, wall = table_wall_per_attempt(rows)
    if wall is not None:
        out += ["", f"Over the whole table so far: {trials} trials, **{wall:.1f} s of wall time per attempt**."]
    return out


def table_wall_per_attempt(rows: List[Dict]):
    """(trials, wall s per attempt) over every row with a finished scene, weighted by its trials."""
    timed = [r for r in rows if r["scenes_finished"] and r["wall_per_attempt_s"] is not None and r["trials"]]
    trials = sum(r["trials"] for r in timed)
    return trials, (sum(r["wall_per_attempt_s"] * r["trials"] for r in timed) / trials if trials else None)
