"""An experiment's report.md: the metrics table, the scenes, the failure reasons, and plots
(outcome per attempt, cycle-time histogram, failure reasons, time per loop state) with a tray
image per scene."""

from __future__ import annotations

from collections import Counter
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from fruitpack.loop.metrics import summarise

METRIC_ROWS = [  # (key, label, format); a rate with a `<key>_ci95` is shown with its interval
    ("attempts", "attempts (the hand moved towards a chosen grasp)", "{}"),
    ("trials", "trials (gripper closed)", "{}"),
    ("placed", "placed (loop)", "{}"),
    ("placed_in_cells", "placed in cells (sim truth)", "{}"),
    ("dropped", "dropped", "{}"),
    ("reflexes", "collision reflexes", "{}"),
    ("success_per_attempt", "success per attempt", "{:.1%}"),
    ("success_rate", "success rate (per trial)", "{:.1%}"),
    ("clearance", "clearance", "{:.1%}"),
    ("grasp_feasibility", "grasp feasibility (reached)", "{:.1%}"),
    ("grasp_plan_acceptance", "grasp plans accepted (reached, collision-free, straight approach)", "{:.1%}"),
    ("views_per_grasp", "views per grasp", "{:.2f}"),
    ("nudges", "nudges (fruit rolled off a crate wall, then an attempt)", "{}"),
    ("cycle_time_s", "cycle time (sim s / placed)", "{:.1f}"),
    ("wall_per_attempt_s", "wall s / attempt", "{:.1f}"),
    ("wall_per_attempt_total_s", "wall s / attempt, launches included", "{:.1f}"),
    ("perception_latency_ms", "perception latency (ms)", "{:.0f}"),
    ("placed_per_minute", "placed per minute (robot clock)", "{:.2f}"),
    ("idle_share", "idle share (arm still, waiting for computation)", "{:.1%}"),
    ("frame_to_grasp_ms", "frame to grasp decision (ms, median)", "{:.0f}"),
    ("max_grip_force_n", "max grip force (N)", "{:.1f}"),
    ("impacts", "impacts per fruit out of the crate", "{:.2f}"),
    ("bruise_events", "bruise events", "{}"),
    ("bruise_share", "bruised share of the placed fruit", "{:.1%}"),
    ("vgn_success_rate_pct", "VGN success rate (%)", "{:.1f}"),
    ("vgn_percent_cleared_pct", "VGN percent cleared (%)", "{:.1f}"),
    ("wall_s", "wall time of the scenes (s)", "{:.0f}"),
]


def rate_text(m: dict, key: str, fmt: str = "{:.1%}") -> str:
    """A rate with its Wilson 95 % interval where the summary has one: `96.0 % [92.1, 98.0]`."""
    if m.get(key) is None:
        return "-"
    ci = m.get(f"{key}_ci95")
    text = fmt.format(m[key])
    if not ci:
        return text
    if "%" in fmt:
        return f"{text} [{100 * ci[0]:.1f}, {100 * ci[1]:.1f}]"
    return f"{text} [{fmt.format(ci[0])}, {fmt.format(ci[1])}]"


def metric_lines(m: dict) -> list[str]:
    out = ["| metric | value |", "|---|---|"]
    for key, label, fmt in METRIC_ROWS:
        if m.get(key) is not None:
            out.append(f"| {label} | {rate_text(m, key, fmt)} |")
    return out


def outcome(a: dict) -> str:
    if a["placed"]:
        return "placed"
    if a["dropped"]:
        return "dropped"
    return a.get("reason") or "failed"


def time_per_state(attempts: Sequence[dict]) -> list[tuple[str, float, float]]:
    """(state, mean wall s, mean robot-clock s) per attempt, slowest in wall time first, over
    the attempts that recorded their states' times; the rest of an attempt's wall time (between
    states) is "between states"."""
    timed = [a for a in attempts if a.get("state_wall_s")]
    if not timed:
        return []
    wall: dict[str, float] = {}
    sim: dict[str, float] = {}
    for a in timed:
        for k, v in a["state_wall_s"].items():
            wall[k] = wall.get(k, 0.0) + v
        for k, v in a.get("state_sim_s", {}).items():
            sim[k] = sim.get(k, 0.0) + v
    rows = [(k, wall[k] / len(timed), sim.get(k, 0.0) / len(timed)) for k in wall]
    between_wall = sum(a["wall_s"] - sum(a["state_wall_s"].values()) for a in timed) / len(timed)
    between_sim = sum(a["sim_time_s"] - sum(a.get("state_sim_s", {}).values()) for a in timed) / len(timed)
    rows.append(("between states", between_wall, between_sim))
    return sorted(rows, key=lambda r: -r[1])


def write_run_report(out: Path, attempts: Sequence[dict], fruit_present: int | None = None) -> tuple[Path, dict]:
    """`fruitpack report DIR`: the report of any run's attempts.jsonl (a hardware run's too: no
    scenes, no sim truth), in DIR/report.md with its plots; (the path, the summary)."""
    figures = out / "report"
    figures.mkdir(parents=True, exist_ok=True)
    _plots(figures, [a for a in attempts if a.get("closed", True)])
    summary = summarise(attempts, fruit_present if fruit_present is not None else len(attempts))
    lines = [
        f"# Run: {out.name}",
        "",
        f"{len(attempts)} attempts from `attempts.jsonl`"
        + ("" if fruit_present is None else f", {fruit_present} fruit present")
        + ". Counted by the loop (no sim truth); clearance counts "
        + ("the fruit present given." if fruit_present is not None else "the attempts (no --fruit-present given)."),
        "",
        *metric_lines(summary),
        "",
        *outcome_lines(figures, summary, attempts),
    ]
    path = out / "report.md"
    path.write_text("\n".join(lines))
    return path, summary


def write_report(out: Path, summary: dict, attempts: Sequence[dict]) -> Path:
    figures = out / "report"
    figures.mkdir(parents=True, exist_ok=True)
    _plots(figures, [a for a in attempts if a.get("closed", True)])
    spec = summary["spec"]
    lines = [
        f"# Experiment: {spec['fruit']}, {spec['scenes']} scene(s) of {spec['count']}, seeds from {spec['seed']}",
        "",
        f"Protocol `{spec['protocol']}`, grasps `{spec['grasp']}`, next-best-view {'on' if spec['nbv'] else 'off'}, "
        f"collision check {'on' if spec['collision_check'] else 'off'}, modified score "
        f"{'on' if spec['modified_score'] else 'off'}. {summary['scenes_finished']} of {len(summary['scenes'])} "
        f"scenes finished; the figures count those."
        + (" Code: " + ", ".join(f"`{c}`" for c in summary["code"]) + "." if summary.get("code") else ""),
        "",
        *metric_lines(summary),
        "",
        "## Scenes",
        "",
        "| scene | seed | finished | trials | placed | in cells | stop | tray |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for s in summary["scenes"]:
        tray = f"scene_{s['scene']:03d}_seed_{s['seed']}/tray_end.png"
        shown = f"![tray]({tray})" if (out / tray).exists() else "-"
        lines.append(
            f"| {s['scene']} | {s['seed']} | {'yes' if s['finished'] else 'no'} | {s['trials']} | "
            f"{s['placed']} | {'-' if s['placed_in_cells'] is None else s['placed_in_cells']} | "
            f"{s['stop_reason']} | {shown} |"
        )
    lines += ["", *outcome_lines(out / "report", summary, attempts)]
    path = out / "report.md"
    path.write_text("\n".join(lines))
    return path


def outcome_lines(figures: Path, summary: dict, attempts: Sequence[dict]) -> list[str]:
    """The report's sections every run has: why attempts failed, damage where the sim measured
    it, where an attempt's time went, the frame-to-grasp stages, with their plots in `figures`."""
    closed = [a for a in attempts if a.get("closed", True)]
    lines = []
    reasons = Counter(outcome(a) for a in attempts if not a["placed"])
    failures = {r: n for r, n in (summary.get("failures") or {}).items() if n}
    lines += [
        "## Why attempts failed",
        "",
        f"Outcomes of the {summary.get('attempts', len(attempts))} attempts by reason (SPEC's `failures`): "
        + (", ".join(f"{r} {n}" for r, n in sorted(failures.items(), key=lambda x: -x[1])) or "none")
        + ".",
        "",
        "In the loop's words:",
        "",
    ]
    lines += [f"- {r}: {n}" for r, n in reasons.most_common()] or ["- none"]
    lines += [
        "",
        "![outcome per attempt](report/outcomes.png)",
        "",
        "![cycle times](report/cycle_times.png)",
        "",
        "![failure reasons](report/failures.png)",
        "",
    ]
    if summary.get("impact_energy_ratio") is not None:
        _damage_plot(figures, summary)
        lines += [
            "## Damage",
            "",
            f"Impacts of the {summary['fruit_left_crate']} fruit the robot took out of the crate (contact "
            f"episodes above 1 N, sim truth): {summary['impact_episodes']}"
            + ("" if summary.get("impacts") is None else f" ({summary['impacts']:.2f} a fruit)")
            + ", "
            f"{summary['bruise_events']} at or above the kind's bruise threshold; bruised share of the placed "
            f"fruit {rate_text(summary, 'bruise_share')}; largest grip force {summary['max_grip_force_n']:.1f} N.",
            "",
            "![impact energies](report/impacts.png)",
            "",
        ]
    states = time_per_state(closed)
    if states:
        lines += [
            "## Where an attempt's time went",
            "",
            f"Mean seconds per attempt in each state of the loop ({sum(1 for a in closed if a.get('state_wall_s'))} "
            "attempts; every view and retry of the cycle counted):",
            "",
            "| state | wall s | robot-clock s |",
            "|---|---|---|",
        ]
        lines += [f"| {k} | {w:.2f} | {t:.2f} |" for k, w, t in states]
        lines += ["", "![time per state](report/time_per_state.png)", ""]
    stages = [a["frame_to_grasp_stages_ms"] for a in attempts if a.get("frame_to_grasp_stages_ms")]
    if stages:
        names = list(dict.fromkeys(k for st in stages for k in st))
        lines += [
            "## From a frame to the grasp decision",
            "",
            f"Median milliseconds per stage over the {len(stages)} attempts that recorded them (the frame's age on "
            f"the robot's clock, then wall time; total median {summary.get('frame_to_grasp_ms') or 0:.0f} ms):",
            "",
            "| stage | median ms | 90th percentile ms |",
            "|---|---|---|",
        ]
        for k in names:
            v = [st[k] for st in stages if k in st]
            lines.append(f"| {k} | {np.median(v):.0f} | {np.percentile(v, 90):.0f} |")
        lines.append("")
    return lines


def _damage_plot(figures: Path, summary: dict) -> None:
    """Histogram of the impacts' energies as a share of their fruit's bruise threshold."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ratios = np.asarray(summary["impact_energy_ratio"], float)
    fig, ax = plt.subplots(figsize=(6, 3.2))
    top = max(1.5, float(ratios.max(initial=0.0)) * 1.05)
    ax.hist(np.clip(ratios, 0, top), bins=np.linspace(0, top, 31), color="tab:blue")
    ax.axvline(1.0, color="tab:red", lw=1.2, label="bruise threshold")
    ax.set_xlabel("impact energy / the fruit's bruise threshold")
    ax.set_ylabel("impacts")
    ax.set_title(f"{len(ratios)} impacts, {int(np.sum(ratios >= 1.0))} at or over the threshold")
    ax.legend()
    fig.tight_layout()
    fig.savefig(figures / "impacts.png", dpi=110)
    plt.close(fig)


def _plots(figures: Path, attempts: Sequence[dict]) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    colours = {"placed": "tab:green", "dropped": "tab:orange"}
    fig, ax = plt.subplots(figsize=(8, 2.6))
    for i, a in enumerate(attempts):
        o = outcome(a)
        ax.bar(i, 1, color=colours.get(o, "tab:red"), width=0.9)
        if i and a.get("scene") != attempts[i - 1].get("scene"):
            ax.axvline(i - 0.5, color="k", lw=0.6)
    ax.set_yticks([])
    ax.set_xlabel("attempt (scenes split by black lines)")
    ax.set_title("outcome per attempt: green placed, orange dropped, red failed")
    fig.tight_layout()
    fig.savefig(figures / "outcomes.png", dpi=110)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(6, 3.2))
    if attempts:
        ax.hist([a["sim_time_s"] for a in attempts], bins=15, alpha=0.7, label="sim time")
        ax.hist([a["wall_s"] for a in attempts], bins=15, alpha=0.7, label="wall time")
        ax.legend()
    ax.set_xlabel("seconds per attempt")
    ax.set_ylabel("attempts")
    fig.tight_layout()
    fig.savefig(figures / "cycle_times.png", dpi=110)
    plt.close(fig)

    states = time_per_state(attempts)
    if states:
        fig, ax = plt.subplots(figsize=(6, 0.3 * len(states) + 1.2))
        y = range(len(states))
        ax.barh([v - 0.2 for v in y], [w for _, w, _ in states], height=0.4, label="wall")
        ax.barh([v + 0.2 for v in y], [t for _, _, t in states], height=0.4, label="robot clock")
        ax.set_yticks(list(y), [k for k, _, _ in states], fontsize=7)
        ax.invert_yaxis()
        ax.set_xlabel("mean seconds per attempt")
        ax.legend()
        fig.tight_layout()
        fig.savefig(figures / "time_per_state.png", dpi=110)
        plt.close(fig)

    reasons = Counter(outcome(a) for a in attempts if not a["placed"])
    fig, ax = plt.subplots(figsize=(6, 3.2))
    if reasons:
        names, counts = zip(*reasons.most_common())
        ax.barh(range(len(names)), counts, color="tab:red")
        ax.set_yticks(range(len(names)), [n[:40] for n in names], fontsize=7)
    ax.set_xlabel("attempts")
    ax.set_title("why attempts failed")
    fig.tight_layout()
    fig.savefig(figures / "failures.png", dpi=110)
    plt.close(fig)
