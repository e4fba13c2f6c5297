"""`fruitpack shift`: N trays in the simulation, headless, through sim.launch with the loop
continuous and the sim's packer (shift_operator) swapping trays and refilling the crate; the
shift's figures (SPEC's `fruitpack shift` keys) from its journal, with a report and a plot."""

from __future__ import annotations

import json
import shutil
from collections.abc import Callable
from pathlib import Path

from fruitpack.experiments.accounting import TrayCheck, grading_figures, shift_summary
from fruitpack.experiments.episode import read_jsonl, run_episode
from fruitpack.experiments.shift_journal import ShiftJournal, cut_attempts
from fruitpack.stats import wilson_interval

JOURNAL = "shift.jsonl"
SPEC = "shift_spec.json"  # what the shift asked: a resume must ask the same
STATES = "states"  # the sim's restart points, one per tray start and end


def run_shift(
    fruit: str,
    count: int,
    seed: int,
    trays: int,
    out: Path,
    realism: str = "field",
    per_tray: int = 18,
    timeout_s: float = 4 * 3600.0,
    on_attempt: Callable[[dict], None] | None = None,
    resume: bool = False,
    on_resume: Callable[[list[dict]], None] | None = None,
    grading: bool = False,
) -> dict:
    """Run the shift and summarise it. A fresh shift needs an `out` without one; `resume` goes on
    with the shift in `out` from its journal (the tray it was on restarted from that tray's
    start, the attempts made since cut), or only summarises a shift that had finished;
    `on_resume` gets the attempts kept (a progress bar starts from them); `grading`: each held
    fruit inspected and graded, rejects to the reject bin (loop.grading)."""
    out = Path(out).resolve()
    out.mkdir(parents=True, exist_ok=True)
    spec = dict(fruit=fruit, count=count, seed=seed, trays=trays, per_tray=per_tray, realism=realism)
    if grading:  # (only then: a spec from before grading has no such key, and resumes as it was)
        spec["grading"] = True
    journal = ShiftJournal(out / JOURNAL)
    if resume:
        _check_same(out / SPEC, spec)
        journal.repair()
        extra = _restart_args(journal, out, trays)
        if on_resume is not None:
            on_resume(read_jsonl(out / "attempts.jsonl"))
    else:
        if (out / SPEC).exists() or journal.path.exists():
            raise RuntimeError(f"{out} holds a shift already: --resume it or choose another --out")
        shutil.rmtree(out / STATES, ignore_errors=True)
        (out / SPEC).write_text(json.dumps(spec, indent=1) + "\n")
        extra = []
    episode = None
    if extra is not None:
        episode = run_episode(
            fruit,
            count,
            seed,
            out,
            timeout_s=timeout_s,
            resume=resume,
            on_attempt=on_attempt,
            extra_args=[
                f"shift_trays:={trays}",
                f"shift_journal:={journal.path}",
                f"shift_states:={out / STATES}",
                f"grading:={str(grading).lower()}",
                *extra,
            ],
            realism=realism,
            max_placed=per_tray,
        )
    summary = summarise_shift(out, trays, fruit)
    attempts = read_jsonl(out / "attempts.jsonl")
    placed = sum(bool(a["placed"]) for a in attempts)
    summary.update(loop_events(attempts))
    summary.update(
        fruit=fruit,
        count=count,
        seed=seed,
        realism=realism,
        fruit_per_tray=per_tray,
        grading=grading,
        wall_s=None if episode is None else episode["wall_s"],  # this run's (a resumed shift's last)
        attempts=len(attempts),
        # the loop's own count over every attempt of the shift (the journal's checks hold the truth)
        success_per_attempt=placed / len(attempts) if attempts else None,
        success_per_attempt_ci95=wilson_interval(placed, len(attempts)),
        stop_reason="finished before" if episode is None else episode["stop_reason"],
    )
    (out / "shift_summary.json").write_text(json.dumps(summary, indent=1) + "\n")
    write_report(out, summary)
    return summary


def _check_same(path: Path, spec: dict) -> None:
    if not path.exists():
        raise RuntimeError(f"{path.parent} holds no shift to resume (no {path.name})")
    old = json.loads(path.read_text())
    changed = [k for k in spec if old.get(k) != spec[k]]
    if changed:
        raise RuntimeError(
            "--resume with a different shift ("
            + ", ".join(f"{k} {old.get(k)} -> {spec[k]}" for k in changed)
            + f") than the one in {path.parent}"
        )


def _restart_args(journal: ShiftJournal, out: Path, trays: int) -> list[str] | None:
    """sim.launch's arguments that restart the journal's shift where it counts from, with
    attempts.jsonl cut to match; None when the shift had finished (nothing to run)."""
    state = journal.state()
    if state.finished:
        return None
    cut_attempts(out / "attempts.jsonl", state.attempts_before or 0)
    if state.restart_from is None:  # killed before its first tray started: from the seed again
        return []
    swap = state.restart_swap and state.next_tray < trays  # after the last tray the shift only ends
    return [
        f"shift_resume:={state.restart_from}",
        f"shift_resume_swap:={str(swap).lower()}",
        f"shift_tray:={state.next_tray}",
    ]


def summarise_shift(out: Path, trays: int, fruit: str = "apple") -> dict:
    """The journal's figures: trays completed, the accounting, placements, the shift's robot
    time from its first event to its last, and once it is done the sorting's (grading_figures,
    for a graded kind)."""
    journal = ShiftJournal(out / JOURNAL)
    state = journal.state()
    checks = [TrayCheck.from_json(d["check"]) for d in state.trays_done]
    ledger = journal.ledger()
    times = [e["t"] for e in state.events if "t" in e]
    sim_s = (max(times) - min(times)) if len(times) > 1 else 0.0
    s = shift_summary(ledger, checks, trays_completed=len(state.trays_done), sim_time_s=sim_s)
    graded = {int(k): v for e in state.events for k, v in e.get("graded", {}).items()}
    if graded and state.finished:  # every fruit's place is known once the shift is done
        from fruitpack.grading import load_standard

        s.update(grading_figures(ledger.place, graded, load_standard(fruit).reject))
    s.update(
        trays_asked=trays,
        finished=state.finished,
        sim_time_s=round(sim_s, 1),
        per_tray=[{"tray": d["tray"], **_tray_figures(c)} for d, c in zip(state.trays_done, checks, strict=True)],
    )
    return s


def loop_events(attempts: list[dict]) -> dict:
    """What the loop caught on its own, from its attempts: slips in the carry (carried back to
    the crate, or fallen) and cells placed into a second time on one tray (a tray check found
    the first fruit gone)."""
    slipped = [a for a in attempts if "slipped in the carry" in str(a.get("reason", ""))]
    fills: dict[tuple, int] = {}
    for a in attempts:
        if a["placed"] and a.get("cell") is not None:
            key = (int(a.get("tray", 0)), int(a["cell"]))
            fills[key] = fills.get(key, 0) + 1
    return {
        "slips_caught": len(slipped),
        "slips_put_back": sum(not a["dropped"] for a in slipped),
        "cells_filled_again": sum(n - 1 for n in fills.values()),
    }


def _tray_figures(c: TrayCheck) -> dict:
    errors = sorted(c.errors_mm.values())
    return {
        "in_cells": len(c.in_cells),
        "out_of_cell": len(c.out_of_cell),
        "empty_filled": len(c.empty_filled),
        "placement_error_mm": errors[len(errors) // 2] if errors else None,
    }


def write_report(out: Path, s: dict) -> Path:
    """report.md with the per-tray table, and placement_errors.png (the errors' histogram)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    journal = ShiftJournal(out / JOURNAL)
    errors = [e for d in journal.state().trays_done for _, e in d["check"]["errors_mm"]]
    fig, ax = plt.subplots(figsize=(5, 3))
    ax.hist(errors, bins=20, range=(0, 42.5))
    ax.set_xlabel("placement error: fruit centre to cell centre (mm, sim truth)")
    ax.set_ylabel("fruit")
    fig.tight_layout()
    fig.savefig(out / "placement_errors.png", dpi=100)
    plt.close(fig)
    lines = [
        f"# Shift: {s['trays_completed']} of {s['trays_asked']} trays, {s['fruit']}, seed {s['seed']}, "
        f"realism {s['realism']}",
        "",
        f"Fruit in: {s['fruit_in']}; on trays: {s['in_tray']}; rejected: {s['rejected']}; left in the crate: "
        f"{s['left_in_crate']}; elsewhere: {s['elsewhere']}; accounting balanced: {s['accounting_balanced']}.",
        f"Out of their cell: {s['out_of_cell']} ({_pct(s['out_of_cell_share'], s['out_of_cell_share_ci95'])}); "
        f"placement error median {_mm(s['placement_error_mm'])}; placed per hour (sim time) "
        f"{_num(s['placed_per_hour'])} over {s['sim_time_s']:.0f} s.",
        f"Caught by the loop: {s.get('slips_caught', 0)} slips in the carry ({s.get('slips_put_back', 0)} carried "
        f"back to the crate), {s.get('cells_filled_again', 0)} cells filled again after a tray check.",
        *_grading_lines(s),
        "",
        "| tray | in cells | out of cell | filled cells left empty | placement error (median) |",
        "|---|---|---|---|---|",
        *[
            f"| {t['tray']} | {t['in_cells']} | {t['out_of_cell']} | {t['empty_filled']} | {_mm(t['placement_error_mm'])} |"
            for t in s["per_tray"]
        ],
        "",
        "![placement errors](placement_errors.png)",
        "",
    ]
    path = out / "report.md"
    path.write_text("\n".join(lines))
    return path


def _grading_lines(s: dict) -> list[str]:
    """The sorting's figures (a shift with grading, once done), each rate with its denominator."""
    if s.get("defect_recall_ci95") is None and s.get("best_side_up_share_ci95") is None:
        return []
    return [
        f"Sorted (by the sim's truth): {s['sorted']} fruit, {s['true_rejects']} of them rejects; set aside "
        f"{_pct(s['defect_recall'], s['defect_recall_ci95'])} of the rejects (defect_recall), of those set aside "
        f"{_pct(s['defect_precision'], s['defect_precision_ci95'])} rejects (defect_precision); rejects in a tray "
        f"cell: {s['rejects_in_tray']}.",
        f"Best side up: {_pct(s['best_side_up_share'], s['best_side_up_share_ci95'])} of the sound fruit on trays; "
        f"{_pct(s['best_side_up_share_with_defect'], s['best_side_up_share_with_defect_ci95'])} of the "
        f"{s['sound_with_defect_on_trays']} with a defect.",
    ]


def _pct(x, ci) -> str:
    return "-" if x is None else f"{x:.1%} [{ci[0]:.1%}, {ci[1]:.1%}]"


def _mm(x) -> str:
    return "-" if x is None else f"{x:.1f} mm"


def _num(x) -> str:
    return "-" if x is None else f"{x:.0f}"
