"""`fruitpack experiment --table`: the rows of the thesis's Table 5.1, each an experiment (for the
grasp network and the geometric baseline), next to the thesis's own figures, in DIR/report.md.
Every row resumes, so the table can be run in parts.

Two layouts. `thesis` (the nominal world's default): the thesis's scenes (8 of 15 apples, ...).
`benchmark` (the field profile's default, SPEC's benchmark seeds from 100,000): the thesis's
scenes with 60 bananas instead of 12, plus the apple row with next-best-view off and with the
collision check off (network grasps, on the apple row's first scenes); the thesis's layout
is reported as a labelled subset (its first scenes), and rows are compared pairwise on the
scenes both ran (the same seeds), with the interval of the difference."""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import dataclass, replace
from pathlib import Path

from fruitpack.experiments.episode import run_episode
from fruitpack.experiments.runner import GRASPS, Experiment, ExperimentSpec
from fruitpack.stats import paired_difference, wilson_interval


@dataclass(frozen=True)
class TableRow:
    name: str
    fruit: str
    scenes: int
    count: int
    modified_score: bool
    thesis: dict[str, float] | None  # the thesis's success rate, clearance, feasibility (Table 5.1); None: no row
    nbv: bool = True
    collision_check: bool = True
    grasps: Sequence[str] = GRASPS  # the generators the row runs with

    def slug(self) -> str:
        return self.name.replace(" ", "_").replace(",", "")


THESIS_TABLE = [
    TableRow("apple", "apple", 8, 15, True, {"success_rate": 0.817, "clearance": 0.92, "grasp_feasibility": 0.93}),
    TableRow("orange", "orange", 3, 14, True, {"success_rate": 0.77, "clearance": 0.85, "grasp_feasibility": 0.92}),
    TableRow("banana", "banana", 3, 4, True, {"success_rate": 0.27, "clearance": 0.77, "grasp_feasibility": 0.90}),
    TableRow(
        "apple without modified score",
        "apple",
        3,
        15,
        False,
        {"success_rate": 0.79, "clearance": 0.93, "grasp_feasibility": 0.91},
    ),
]
QUICK_COUNT = 5  # --quick: one scene a row, at most this many fruit
LAYOUTS = ("thesis", "benchmark")
BENCHMARK_SEED = 100_000  # SPEC: benchmark reports on seeds 100,000..199,999
# Scenes a benchmark row runs, by row: the thesis's apple scenes (120 apples; under field realism
# about 1.5 attempts an apple on development seeds), 15 scenes of 4 bananas (60; the thesis ran
# 12), and the ablations on the apple row's first 3 scenes, for paired differences. Sized so the
# field table runs in about 10 h on a 2-core machine (an apple scene about 14 min).
BENCHMARK_SCENES = {"apple": 8, "orange": 3, "banana": 15, "apple without modified score": 3}
BENCHMARK_ABLATIONS = [
    TableRow("apple, next-best-view off", "apple", 3, 15, True, None, nbv=False, grasps=("network",)),
    TableRow("apple, collision check off", "apple", 3, 15, True, None, collision_check=False, grasps=("network",)),
]


def table_rows(quick: bool, layout: str = "thesis") -> list[TableRow]:
    if layout not in LAYOUTS:
        raise ValueError(f"table layout must be one of {LAYOUTS}, not '{layout}'")
    rows = list(THESIS_TABLE)
    if layout == "benchmark":
        rows = [replace(r, scenes=BENCHMARK_SCENES[r.name]) for r in rows] + BENCHMARK_ABLATIONS
    if not quick:
        return rows
    return [replace(r, scenes=1, count=min(r.count, QUICK_COUNT)) for r in rows]


def thesis_row(name: str) -> TableRow | None:
    return next((r for r in THESIS_TABLE if r.name == name), None)


def thesis_layout(name: str) -> str:
    r = thesis_row(name)
    return "-" if r is None else f"{r.scenes} scenes of {r.count}"


def run_table(
    out: Path,
    quick: bool = False,
    seed: int | None = None,
    grasps: Sequence[str] = GRASPS,
    jobs: int = 1,
    episode=run_episode,
    on_attempt=None,
    progress: bool = True,
    minutes_per_scene: float = 30.0,
    report_only: bool = False,
    realism: str = "nominal",
    layout: str | None = None,
) -> dict:
    """Every row, resumed; report_only: run nothing, the table of the scenes finished so far
    (a table run in parts, or one still going in another process). layout: thesis or benchmark
    (default: benchmark in the field profile, else thesis); seed: the first scene's (default:
    the benchmark seeds' first for the benchmark layout, else 0)."""
    out = Path(out)
    layout = layout or ("benchmark" if realism == "field" else "thesis")
    seed = (BENCHMARK_SEED if layout == "benchmark" else 0) if seed is None else seed
    results = []
    for grasp in grasps:
        for row in table_rows(quick, layout):
            if grasp not in row.grasps:
                continue
            spec = ExperimentSpec(
                fruit=row.fruit,
                scenes=row.scenes,
                count=row.count,
                seed=seed,
                grasp=grasp,
                modified_score=row.modified_score,
                nbv=row.nbv,
                collision_check=row.collision_check,
                minutes_per_scene=minutes_per_scene,
                realism=realism,
            )
            experiment = Experiment(spec, out / f"{grasp}_{row.slug()}", episode, on_attempt, progress)
            summary = experiment.report_finished() if report_only else experiment.run(resume=True, jobs=jobs)
            results.append((row, grasp, summary))
    table = {
        "quick": quick,
        "seed": seed,
        "realism": realism,
        "layout": layout,
        "rows": [
            {
                "row": row.name,
                "grasp": grasp,
                "scenes": row.scenes,
                "count": row.count,
                "thesis": row.thesis,
                "thesis_subset": thesis_subset(row, s),
                "scene_results": s.get("scenes", []),
                **{k: s.get(k) for k in ROW_KEYS},
            }
            for row, grasp, s in results
        ],
    }
    table["paired"] = paired_comparisons(table["rows"])
    # here, not at the top: table_report reads this module's rows and rates
    from fruitpack.experiments.table_report import table_markdown, table_wall_per_attempt

    table["trials"], table["wall_per_attempt_s"] = table_wall_per_attempt(table["rows"])
    (out / "table.json").write_text(json.dumps(table, indent=1) + "\n")
    (out / "report.md").write_text(table_markdown(table))
    return table


RATES = ("success_per_attempt", "success_rate", "clearance", "grasp_feasibility", "grasp_plan_acceptance")
ROW_KEYS = (
    "attempts",
    "trials",
    "placed",
    "placed_in_cells",
    *RATES,
    *(f"{k}_ci95" for k in RATES),
    "failures",
    "reflexes",
    "wall_per_attempt_s",
    "wall_s",
    "scenes_finished",
    "bruise_events",
    "bruise_share",
    "bruise_share_ci95",
    "impacts",
    "max_grip_force_n",
    "nudges",
    "code",
    "realism",
    "generator_version",
)


def _scene_counts(scenes: Sequence[dict]) -> list[dict]:
    return [s for s in scenes if s.get("finished") and s.get("placed_in_cells") is not None]


def thesis_subset(row: TableRow, summary: dict) -> dict | None:
    """The row's figures over the thesis's layout (its first scenes), where the row ran more:
    success per attempt and clearance with their intervals."""
    t = thesis_row(row.name)
    if t is None or row.scenes <= t.scenes or t.count != row.count:
        return None
    first = [s for s in summary.get("scenes", []) if s["scene"] < t.scenes]
    done = _scene_counts(first)
    if len(done) < t.scenes:  # the subset is the thesis's scenes, all of them finished
        return None
    placed = sum(s["placed_in_cells"] for s in done)
    attempts = sum(s.get("attempts", 0) for s in done)
    present = row.count * len(done)
    return {
        "scenes": len(done),
        "attempts": attempts,
        "success_per_attempt": placed / attempts if attempts else None,
        "success_per_attempt_ci95": wilson_interval(min(placed, attempts), attempts),
        "clearance": placed / present,
        "clearance_ci95": wilson_interval(placed, present),
    }


PAIRS = [  # (label, row a, grasp a, row b, grasp b): a - b on the seeds both ran
    *[(f"{n}: network - geometric", n, "network", n, "geometric") for n in (r.name for r in THESIS_TABLE)],
    *[(f"{g}: modified score - without", "apple", g, "apple without modified score", g) for g in GRASPS],
    ("apple: next-best-view on - off", "apple", "network", "apple, next-best-view off", "network"),
    ("apple: collision check on - off", "apple", "network", "apple, collision check off", "network"),
]


def paired_comparisons(rows: Sequence[dict]) -> list[dict]:
    """Row minus row per scene of the same seed (success per attempt and clearance of each
    scene), with the mean difference's 95 % interval: the scenes' own difficulty cancels."""
    out = []
    for label, na, ga, nb, gb in PAIRS:
        a = next((r for r in rows if r["row"] == na and r["grasp"] == ga), None)
        b = next((r for r in rows if r["row"] == nb and r["grasp"] == gb), None)
        if a is None or b is None:
            continue
        sa = {s["seed"]: s for s in _scene_counts(a.get("scene_results", []))}
        sb = {s["seed"]: s for s in _scene_counts(b.get("scene_results", []))}
        seeds = sorted(set(sa) & set(sb))
        if not seeds:
            continue
        # Clearance on every shared scene; success per attempt where both rows attempted something.
        attempted = [k for k in seeds if sa[k].get("attempts") and sb[k].get("attempts")]
        entry = {"comparison": label, "scenes": len(seeds)}
        for key, keys, f in (
            ("success_per_attempt", attempted, lambda s: s["placed_in_cells"] / s["attempts"]),
            ("clearance", seeds, lambda s, n=a["count"]: s["placed_in_cells"] / n),
        ):
            if not keys:
                entry[key], entry[f"{key}_ci95"] = None, None
                continue
            mean, ci = paired_difference([f(sa[k]) for k in keys], [f(sb[k]) for k in keys])
            entry[key] = mean
            entry[f"{key}_ci95"] = ci
        out.append(entry)
    return out
