"""Where every fruit of a shift ended, from the sim's truth (issue 32): each fruit in exactly one
place (a tray cell, the reject area, the crate, elsewhere), each tray's placements checked
against the cells the loop filled, and the shift's figures under SPEC's `fruitpack shift` keys.

A fruit is in its cell when its centre lies inside the square of a cell the loop filled (the
cell's pitch on a side): a fruit centred elsewhere on the tray, or a second fruit in one cell,
is out of its cell. The placement error is the horizontal distance from a fruit's centre to its
cell's centre."""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from fruitpack.stats import wilson_interval
from fruitpack.workcell import Tray

PLACES = ("tray", "reject", "crate", "elsewhere")


@dataclass(frozen=True)
class TrayCheck:
    """One tray's placements by the sim's truth, against the cells the loop says it filled."""

    in_cells: dict[int, tuple[int, int]]  # fruit id -> its cell (row, col)
    errors_mm: dict[int, float]  # fruit id -> centre to cell centre, for the fruit in cells
    out_of_cell: list[int]  # fruit ids on the tray and not centred in a filled cell of their own
    empty_filled: list[tuple[int, int]]  # cells the loop filled that hold no fruit

    @property
    def on_tray(self) -> int:
        return len(self.in_cells) + len(self.out_of_cell)

    def to_json(self) -> dict:
        """JSON's form (its keys are strings and it has no tuples): lists of [fruit, row, col]."""
        return {
            "in_cells": [[f, *c] for f, c in sorted(self.in_cells.items())],
            "errors_mm": [[f, round(e, 2)] for f, e in sorted(self.errors_mm.items())],
            "out_of_cell": list(self.out_of_cell),
            "empty_filled": [list(c) for c in self.empty_filled],
        }

    @staticmethod
    def from_json(d: dict) -> TrayCheck:
        return TrayCheck(
            {int(f): (int(r), int(c)) for f, r, c in d["in_cells"]},
            {int(f): float(e) for f, e in d["errors_mm"]},
            [int(f) for f in d["out_of_cell"]],
            [(int(r), int(c)) for r, c in d["empty_filled"]],
        )


def nearest_cell(tray: Tray, position: np.ndarray) -> tuple[tuple[int, int], np.ndarray]:
    """The fruit cell whose centre is nearest to `position` (world) in the tray's plane, and the
    offset from that centre in the tray frame (x, y)."""
    T = tray.pose()
    local = T[:3, :3].T @ (np.asarray(position, float) - T[:3, 3])
    cells = tray.fruit_cells()
    centres = np.array([tray.cell_center_local(r, c)[:2] for r, c in cells])
    i = int(np.argmin(np.linalg.norm(centres - local[:2], axis=1)))
    return cells[i], local[:2] - centres[i]


def check_tray(tray: Tray, on_tray: Mapping[int, np.ndarray], filled: Iterable[tuple[int, int]]) -> TrayCheck:
    """on_tray: fruit id -> world position of every fruit the sim finds on this tray; filled: the
    cells the loop placed into. A filled cell takes the fruit nearest its centre; any other fruit
    centred in it is out of its cell."""
    filled = {tuple(c) for c in filled}
    claims: dict[tuple[int, int], list[tuple[float, int]]] = {}
    out: list[int] = []
    for fid, p in on_tray.items():
        cell, offset = nearest_cell(tray, p)
        if cell in filled and np.all(np.abs(offset) <= tray.pitch / 2):
            claims.setdefault(cell, []).append((float(np.linalg.norm(offset)), fid))
        else:
            out.append(fid)
    in_cells, errors = {}, {}
    for cell, fruit in claims.items():
        fruit.sort()
        error, fid = fruit[0]
        in_cells[fid], errors[fid] = cell, 1e3 * error
        out.extend(f for _, f in fruit[1:])
    return TrayCheck(in_cells, errors, sorted(out), sorted(filled - set(claims)))


@dataclass
class ShiftLedger:
    """Every fruit that came into the crate during a shift, and the one place it ended.

    `arrive` records a batch put into the crate (the first fill and each refill); `leave` records
    where a fruit left the scene for good (a tray taken away, a reject bin emptied, a fruit off
    the table); `close` puts whatever is still in the scene at the end of the shift where it is.
    A fruit that arrives twice, or ends in two places, is an error: that is the accounting the
    report promises, so the ledger refuses it rather than count it."""

    arrived: list[int] = field(default_factory=list)
    place: dict[int, str] = field(default_factory=dict)

    def arrive(self, fruit_ids: Iterable[int]) -> None:
        ids = list(fruit_ids)
        again = set(ids) & set(self.arrived) or {f for f in ids if ids.count(f) > 1}
        if again:
            raise ValueError(f"fruit {sorted(again)} arrived twice")
        self.arrived.extend(ids)

    def leave(self, fruit_id: int, place: str) -> None:
        if place not in PLACES:
            raise ValueError(f"unknown place {place!r} (one of {', '.join(PLACES)})")
        if fruit_id not in self.arrived:
            raise ValueError(f"fruit {fruit_id} never arrived")
        if fruit_id in self.place:
            raise ValueError(f"fruit {fruit_id} already ended in {self.place[fruit_id]}, now {place}")
        self.place[fruit_id] = place

    def close(self, locations: Mapping[int, str]) -> None:
        """locations: fruit id -> the sim's location (crate, tray, gripper, table, floor, other)
        of every fruit still in the scene when the shift ends."""
        for fid, loc in locations.items():
            self.leave(fid, {"crate": "crate", "tray": "tray", "reject": "reject"}.get(loc, "elsewhere"))
        missing = sorted(set(self.arrived) - set(self.place))
        if missing:
            raise ValueError(f"fruit {missing} arrived and ended nowhere")

    def counts(self) -> dict[str, int]:
        c = {p: sum(v == p for v in self.place.values()) for p in PLACES}
        return {"fruit_in": len(self.arrived), **c}

    def balanced(self) -> bool:
        c = self.counts()
        return len(self.place) == c["fruit_in"] and sum(c[p] for p in PLACES) == c["fruit_in"]


def grading_marks(truth: Sequence[dict]) -> dict[int, list]:
    """The sim's grading truth of these fruit (truth dicts; graded kinds only): id -> [grade,
    defective, best_side_up], grading_figures' `graded`."""
    return {int(f["id"]): [f["grade"], bool(f["defective"]), bool(f["best_side_up"])] for f in truth if f.get("grade")}


def grading_figures(places: Mapping[int, str], graded: Mapping[int, Sequence], reject: str) -> dict:
    """SPEC's defect keys of a shift from the sim's truth, over the fruit the loop sorted (those
    that ended on a tray or in the reject area): `defect_recall` = true rejects set aside / true
    rejects sorted, `defect_precision` = true rejects set aside / fruit set aside, `rejects_in_tray`,
    and `best_side_up_share` over the sound fruit on the trays, also over those of them with a
    defect (a defect-free fruit is best side up whichever way it lies). graded: fruit id ->
    (grade, defective, best_side_up); fruit without it (kinds not graded) are left out."""
    sorted_ = [f for f, p in places.items() if p in ("tray", "reject") and f in graded]
    true_rejects = [f for f in sorted_ if graded[f][0] == reject]
    set_aside = [f for f in sorted_ if places[f] == "reject"]
    hit = sum(places[f] == "reject" for f in true_rejects)
    sound = [f for f in sorted_ if places[f] == "tray" and graded[f][0] != reject]
    marked = [f for f in sound if graded[f][1]]
    up, up_marked = sum(bool(graded[f][2]) for f in sound), sum(bool(graded[f][2]) for f in marked)

    def rate(k, n):
        return (k / n if n else None), (wilson_interval(k, n) if n else None)

    out = {"sorted": len(sorted_), "true_rejects": len(true_rejects), "rejects_in_tray": len(true_rejects) - hit}
    for key, (k, n) in {
        "defect_recall": (hit, len(true_rejects)),
        "defect_precision": (hit, len(set_aside)),
        "best_side_up_share": (up, len(sound)),
        "best_side_up_share_with_defect": (up_marked, len(marked)),
    }.items():
        out[key], out[f"{key}_ci95"] = rate(k, n)
    out["sound_with_defect_on_trays"] = len(marked)
    return out


def shift_summary(ledger: ShiftLedger, trays: Sequence[TrayCheck], trays_completed: int, sim_time_s: float) -> dict:
    """SPEC's `fruitpack shift` keys. The defect keys are null here: grading_figures fills them
    where the sim's grading truth is known; `rejected` counts the reject area's fruit."""
    c = ledger.counts()
    on_tray = sum(t.on_tray for t in trays)
    out = sum(len(t.out_of_cell) for t in trays)
    errors = [e for t in trays for e in t.errors_mm.values()]
    in_cells = sum(len(t.in_cells) for t in trays)
    return {
        "trays_completed": trays_completed,
        "fruit_in": c["fruit_in"],
        "in_tray": c["tray"],
        "rejected": c["reject"],
        "left_in_crate": c["crate"],
        "elsewhere": c["elsewhere"],
        "accounting_balanced": ledger.balanced(),
        "in_cells": in_cells,
        "out_of_cell": out,
        "out_of_cell_share": out / on_tray if on_tray else None,
        "out_of_cell_share_ci95": wilson_interval(out, on_tray) if on_tray else None,
        "placed_per_hour": 3600.0 * in_cells / sim_time_s if sim_time_s > 0 else None,
        "placement_error_mm": float(np.median(errors)) if errors else None,
        "placement_error_std_mm": float(np.std(errors)) if errors else None,
        "defect_recall": None,
        "defect_precision": None,
        "best_side_up_share": None,
    }
