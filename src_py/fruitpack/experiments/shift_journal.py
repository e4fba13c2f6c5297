"""A shift's journal (issue 32): one JSON line per event, flushed to disk as it happens, so that a
killed shift resumes from the start of the tray it was on, with nothing lost or counted twice.

Events, in the order a shift writes them:
- `batch`: fruit put into the crate (`fruit_ids`, `seed`), the first fill and every refill;
- `tray_start`: a tray begins (`tray`; `snapshot`: where the runner keeps the scene's state at
  that moment, to restart the tray from it; `attempts`: the loop's attempts.jsonl lines then);
- `tray_done`: the tray is full or the shift moves on (`tray`, `placed`: fruit ids that left on
  it, `elsewhere`: fruit ids that left the scene meanwhile, the tray's check and figures;
  `snapshot` and `attempts` as a start's, taken before the tray goes);
- `shift_done`: the shift's end (`locations` of what is still in the scene).
A tray started and not done when the shift was killed is run again from its snapshot; its
partial run counts for nothing. A refill written after that tray's start belongs to the
partial run and is dropped with it. A shift killed after a tray's end and before the next
one's start restarts from that end's snapshot, the full tray swapped first."""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field
from pathlib import Path

from fruitpack.experiments.accounting import ShiftLedger

EVENTS = ("batch", "tray_start", "tray_done", "shift_done")


@dataclass
class ShiftState:
    """What a resumed shift starts from."""

    events: list[dict] = field(default_factory=list)  # the events that count, in order
    trays_done: list[dict] = field(default_factory=list)
    next_tray: int = 0
    restart_from: str | None = None  # the snapshot to restart from (None: start afresh)
    restart_swap: bool = False  # restart_from is a done tray's end: swap its tray before going on
    attempts_before: int | None = None  # attempts.jsonl's lines at restart_from (the rest go)
    superseded: list[int] = field(default_factory=list)  # trays whose partial runs were dropped
    finished: bool = False


class ShiftJournal:
    def __init__(self, path: Path):
        self.path = Path(path)

    def write(self, event: str, **fields) -> None:
        if event not in EVENTS:
            raise ValueError(f"unknown shift event {event!r} (one of {', '.join(EVENTS)})")
        self.path.parent.mkdir(parents=True, exist_ok=True)
        snapshot = fields.get("snapshot")
        if snapshot:  # relative to the journal's folder: a shift's folder can move or be shared
            p = Path(snapshot)
            if p.is_absolute() and p.is_relative_to(self.path.parent.resolve()):
                fields["snapshot"] = str(p.relative_to(self.path.parent.resolve()))
        with open(self.path, "a") as f:
            f.write(json.dumps({"event": event, **fields}) + "\n")
            f.flush()
            os.fsync(f.fileno())  # a tray's record survives a kill right after it

    def repair(self) -> bool:
        """Cut a last line left unfinished by a kill, before a resumed shift appends: it was
        never acted on. True when there was one."""
        if not self.path.exists():
            return False
        data = self.path.read_bytes()
        end = data.rfind(b"\n") + 1
        if end == len(data):
            return False
        with open(self.path, "r+b") as f:
            f.truncate(end)
        return True

    def read(self) -> list[dict]:
        """Every complete line; a last line cut short by a kill is dropped (nothing after it was
        acted on, since each event is written before what follows it starts)."""
        if not self.path.exists():
            return []
        lines = self.path.read_text().split("\n")
        out = []
        for i, line in enumerate(lines):
            if not line.strip():
                continue
            try:
                out.append(json.loads(line))
            except ValueError:
                if i < len(lines) - 1 and any(x.strip() for x in lines[i + 1 :]):
                    raise ValueError(f"{self.path}: line {i + 1} is not JSON and is not the last") from None
        return out

    def _snapshot(self, event: dict) -> str | None:
        """The event's restart point as a path the runner can open (a relative one is the
        journal's folder's)."""
        snapshot = event.get("snapshot")
        return None if not snapshot else str(self.path.parent.resolve() / snapshot)

    def state(self) -> ShiftState:
        s = ShiftState()
        open_tray: tuple[int, str | None, int] | None = None  # (tray, snapshot, events kept before it)
        started_after: dict[int, int] = {}  # tray -> attempts.jsonl's lines at its (last) start
        for e in self.read():
            kind = e.get("event")
            if kind == "tray_start":
                if open_tray is not None:  # started again after a kill: the partial run goes
                    s.superseded.append(open_tray[0])
                    del s.events[open_tray[2] :]
                open_tray = (int(e["tray"]), self._snapshot(e), len(s.events))
                started_after[int(e["tray"])] = int(e.get("attempts", 0))
                s.events.append(e)
            elif kind == "tray_done":
                if open_tray is None or int(e["tray"]) != open_tray[0]:
                    raise ValueError(f"{self.path}: tray {e['tray']} done without its start")
                if any(int(d["tray"]) == int(e["tray"]) for d in s.trays_done):
                    raise ValueError(f"{self.path}: tray {e['tray']} done twice")
                s.events.append(e)
                s.trays_done.append(e)
                open_tray = None
            elif kind in ("batch", "shift_done"):
                s.events.append(e)
                s.finished = s.finished or kind == "shift_done"
            else:
                raise ValueError(f"{self.path}: unknown event {kind!r}")
        if open_tray is not None:
            s.superseded.append(open_tray[0])
            del s.events[open_tray[2] :]
            s.next_tray, s.restart_from = open_tray[0], open_tray[1]
            s.attempts_before = int(started_after.get(open_tray[0], 0))
        else:
            s.next_tray = 1 + max((int(d["tray"]) for d in s.trays_done), default=-1)
            if s.trays_done and not s.finished:
                last = s.trays_done[-1]
                s.restart_from, s.restart_swap = self._snapshot(last), True
                s.attempts_before = int(last.get("attempts", 0))
        return s

    def ledger(self) -> ShiftLedger:
        """The accounting of the events that count: batches in, fruit out on finished trays and
        off the scene, and, once the shift is done, where the rest ended."""
        ledger = ShiftLedger()
        for e in self.state().events:
            if e["event"] == "batch":
                ledger.arrive(e["fruit_ids"])
            elif e["event"] == "tray_done":
                for fid in e.get("placed", []):
                    ledger.leave(fid, "tray")
                for fid in e.get("elsewhere", []):
                    ledger.leave(fid, "elsewhere")
            elif e["event"] == "shift_done":
                ledger.close({int(k): v for k, v in e["locations"].items()})
        return ledger


def cut_attempts(attempts_path: Path, keep: int) -> int:
    """A resumed shift drops the loop's attempts of the tray run again (they are made again from
    its snapshot): attempts.jsonl cut to its first `keep` lines, rewritten whole. The lines cut."""
    if not attempts_path.exists():
        return 0
    lines = [x for x in attempts_path.read_text().splitlines() if x.strip()]
    if keep > len(lines):
        raise ValueError(f"{attempts_path} has {len(lines)} attempts, fewer than the {keep} its tray started after")
    tmp = attempts_path.with_suffix(".tmp")
    tmp.write_text("".join(x + "\n" for x in lines[:keep]))
    os.replace(tmp, attempts_path)
    return len(lines) - keep
