"""The table's report.md (fruitpack.experiments.table): the rows next to the thesis's figures,
damage, the thesis's layout as a labelled subset, the paired comparisons and the ablations."""

from __future__ import annotations

from collections.abc import Sequence

from fruitpack.experiments.report import rate_text
from fruitpack.experiments.table import RATES, thesis_layout


def _pct(v: float | None) -> str:
    return "-" if v is None else f"{v:.1%}"


def _nudges(row: dict) -> str:
    """The row's nudges; '-' where its scenes ran on code before nudges (no attempt has the field)."""
    return "-" if not row.get("scenes_finished") or row.get("nudges") is None else str(row["nudges"])


def table_markdown(table: dict) -> str:
    realism = table.get("realism", "nominal")
    lines = [
        "# The thesis's Table 5.1 in simulation"
        + (" (quick: one scene a row)" if table["quick"] else "")
        + f", realism `{realism}`, {table.get('layout', 'thesis')} layout",
        "",
        "Each row: scenes of `count` fruit from seed "
        f"{table['seed']} on, through sim.launch (the full ROS pipeline, headless). The thesis's "
        "figures are from its real Panda; the simulation's are not the same test, so compare "
        "with care. Each row's own report is in its folder.",
        "",
        "Feasibility is SPEC's and the thesis's: grasps the planner reached (final error under "
        "1 mm) over grasps sent. Plans accepted: of those sent, plans the planner also found "
        "collision-free with a straight approach, the ones the loop executes.",
        "",
        "Nudges: fruit the loop rolled off a crate wall with the closed fingers when no view gave "
        "a grasp (loop.max_nudges), each followed by an attempt; '-' for rows run before there were nudges.",
        "",
        "Rates with their Wilson 95 % intervals. Success per attempt counts every fruit the loop "
        "committed to (the hand moved towards its grasp), blocked approaches and reflexes included; "
        "success per trial only those where the gripper closed (the thesis's rate).",
        "",
        "| row | grasps | attempts | trials | success per attempt | success per trial | clearance | feasibility | plans accepted | nudges | wall s / attempt | thesis: trials | success | clearance | feasibility |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in table["rows"]:
        t = r["thesis"] or {"success_rate": None, "clearance": None, "grasp_feasibility": None}
        wall = "-" if r["wall_per_attempt_s"] is None else f"{r['wall_per_attempt_s']:.1f}"
        ran = bool(r["scenes_finished"])  # a row not run yet has no rates, not zero ones
        rates = [rate_text(r, k) if ran else "-" for k in RATES]  # rows logged before intervals show none
        attempts = "-" if r.get("attempts") is None else r["attempts"]
        lines.append(
            f"| {r['row']} | {r['grasp']} | {attempts} | {r['trials']} ({r['scenes_finished']} of {r['scenes']} "
            f"scenes of {r['count']}) | " + " | ".join(rates) + f" | {_nudges(r)} | {wall} | "
            f"{thesis_layout(r['row'])} | "
            f"{_pct(t['success_rate'])} | {_pct(t['clearance'])} | {_pct(t['grasp_feasibility'])} |"
        )
    code = sorted({c for r in table["rows"] for c in (r.get("code") or [])})
    if code:
        lines += ["", "Code the finished scenes ran on: " + ", ".join(f"`{c}`" for c in code) + "."]
    lines += damage_lines(table["rows"]) + subset_lines(table["rows"]) + paired_lines(table.get("paired") or [])
    return "\n".join(lines + ablation_lines(table["rows"])) + "\n"


def damage_lines(rows: Sequence[dict]) -> list[str]:
    ran = [r for r in rows if r.get("scenes_finished") and r.get("bruise_share") is not None]
    if not ran:
        return []
    out = [
        "",
        "## Damage and reflexes",
        "",
        "Bruised share of the placed fruit (an impact after the fruit left the crate with the energy of "
        "the kind's bruising drop, `fruit.yaml`), impacts per fruit taken out, the largest grip force, "
        "and attempts that ended in a collision reflex.",
        "",
        "| row | grasps | bruised share | impacts per fruit | max grip force (N) | reflexes |",
        "|---|---|---|---|---|---|",
    ]
    for r in ran:
        reflex = f"{r.get('reflexes', 0)} of {r.get('attempts', 0)}"
        impacts = "-" if r.get("impacts") is None else f"{r['impacts']:.2f}"
        out.append(
            f"| {r['row']} | {r['grasp']} | {rate_text(r, 'bruise_share')} | {impacts} | "
            f"{r.get('max_grip_force_n') or 0:.1f} | {reflex} |"
        )
    return out


def subset_lines(rows: Sequence[dict]) -> list[str]:
    shown = [r for r in rows if r.get("thesis_subset")]
    if not shown:
        return []
    out = [
        "",
        "## The thesis's layout, a labelled subset",
        "",
        "Each row's first scenes, as many as the thesis ran (its layout), out of the benchmark's.",
        "",
        "| row | grasps | scenes | attempts | success per attempt | clearance |",
        "|---|---|---|---|---|---|",
    ]
    for r in shown:
        s = r["thesis_subset"]
        out.append(
            f"| {r['row']} | {r['grasp']} | {s['scenes']} of {r['count']} | {s['attempts']} | "
            f"{rate_text(s, 'success_per_attempt')} | {rate_text(s, 'clearance')} |"
        )
    return out


def paired_lines(paired: Sequence[dict]) -> list[str]:
    if not paired:
        return []
    out = [
        "",
        "## Paired comparisons",
        "",
        "Row minus row on the scenes both ran (the same seeds): the mean per-scene difference in "
        "percentage points with its 95 % interval.",
        "",
        "| comparison | scenes | success per attempt | clearance |",
        "|---|---|---|---|",
    ]
    for p in paired:
        cells = [
            "-"
            if p[k] is None
            else f"{100 * p[k]:+.1f} [{100 * p[k + '_ci95'][0]:+.1f}, {100 * p[k + '_ci95'][1]:+.1f}]"
            for k in ("success_per_attempt", "clearance")
        ]
        out.append(f"| {p['comparison']} | {p['scenes']} | " + " | ".join(cells) + " |")
    return out


ABLATION_METRICS = ("success_rate", "clearance", "grasp_feasibility", "grasp_plan_acceptance")


def _ran(rows: list[dict], name: str, grasp: str) -> dict | None:
    return next((r for r in rows if r["row"] == name and r["grasp"] == grasp and r["scenes_finished"]), None)


def ablation_lines(rows: list[dict]) -> list[str]:
    """What each ablation changed, row against row (percentage points; wall s an attempt), and
    the wall time per attempt over every trial run so far."""
    pairs = [
        (f"{name}: network - geometric", _ran(rows, name, "network"), _ran(rows, name, "geometric"))
        for name in dict.fromkeys(r["row"] for r in rows)
    ]
    pairs += [
        (
            f"{grasp}: modified score - without",
            _ran(rows, "apple", grasp),
            _ran(rows, "apple without modified score", grasp),
        )
        for grasp in dict.fromkeys(r["grasp"] for r in rows)
    ]
    out = [
        "",
        "## What each ablation changed",
        "",
        "Row minus row, in percentage points (wall time in s an attempt); only rows with a finished scene.",
        "",
        "| comparison | success | clearance | feasibility | plans accepted | wall s / attempt |",
        "|---|---|---|---|---|---|",
    ]
    for label, a, b in pairs:
        if a is None or b is None:
            continue
        diffs = [f"{100.0 * ((a.get(k) or 0.0) - (b.get(k) or 0.0)):+.1f}" for k in ABLATION_METRICS]
        wall = (
            "-"
            if a["wall_per_attempt_s"] is None or b["wall_per_attempt_s"] is None
            else f"{a['wall_per_attempt_s'] - b['wall_per_attempt_s']:+.1f}"
        )
        out.append(f"| {label} | " + " | ".join(diffs) + f" | {wall} |")
    trials, wall = table_wall_per_attempt(rows)
    if wall is not None:
        out += ["", f"Over the whole table so far: {trials} trials, **{wall:.1f} s of wall time per attempt**."]
    return out


def table_wall_per_attempt(rows: list[dict]):
    """(trials, wall s per attempt) over every row with a finished scene, weighted by its trials."""
    timed = [r for r in rows if r["scenes_finished"] and r["wall_per_attempt_s"] is not None and r["trials"]]
    trials = sum(r["trials"] for r in timed)
    return trials, (sum(r["wall_per_attempt_s"] * r["trials"] for r in timed) / trials if trials else None)
