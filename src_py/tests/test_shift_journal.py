"""A killed shift resumes from its journal (fruitpack.experiments.shift_journal) losing and
doubling nothing."""

import pytest

from fruitpack.experiments.shift_journal import ShiftJournal, cut_attempts


def two_trays(j: ShiftJournal):
    j.write("batch", fruit_ids=list(range(15)), seed=100000)
    j.write("tray_start", tray=0, snapshot="tray_000.json")
    j.write("tray_done", tray=0, placed=list(range(11)), elsewhere=[11])
    j.write("tray_start", tray=1, snapshot="tray_001.json")


def test_a_shift_killed_mid_tray_restarts_that_tray_from_its_snapshot(tmp_path):
    j = ShiftJournal(tmp_path / "shift.jsonl")
    two_trays(j)
    j.write("batch", fruit_ids=list(range(100, 115)), seed=100001)  # a refill in tray 1's partial run
    with open(j.path, "a") as f:
        f.write('{"event": "tray_done", "tray": 1, "placed": [12, 13')  # the kill, mid-line
    s = j.state()
    assert (s.next_tray, s.restart_from, s.superseded) == (1, str(tmp_path / "tray_001.json"), [1])
    assert [e["event"] for e in s.events] == ["batch", "tray_start", "tray_done"]
    assert j.ledger().counts() == {"fruit_in": 15, "tray": 11, "reject": 0, "crate": 0, "elsewhere": 1}

    # The resumed run: tray 1 again from its snapshot, the same refill, the end of the shift.
    assert j.repair() and not j.repair()  # the cut line goes before the resumed run appends
    j.write("tray_start", tray=1, snapshot="tray_001.json")
    j.write("batch", fruit_ids=list(range(100, 115)), seed=100001)
    j.write("tray_done", tray=1, placed=[12, 13, 14, *range(100, 108)], elsewhere=[])
    j.write("shift_done", locations={str(f): "crate" for f in range(108, 115)})
    s = j.state()
    assert s.finished and s.next_tray == 2 and [d["tray"] for d in s.trays_done] == [0, 1]
    ledger = j.ledger()
    assert ledger.counts() == {"fruit_in": 30, "tray": 22, "reject": 0, "crate": 7, "elsewhere": 1}
    assert ledger.balanced()


def test_a_tray_done_twice_or_without_its_start_is_refused(tmp_path):
    j = ShiftJournal(tmp_path / "shift.jsonl")
    two_trays(j)
    j.write("tray_done", tray=1, placed=[12], elsewhere=[])
    j.write("tray_done", tray=1, placed=[13], elsewhere=[])
    with pytest.raises(ValueError, match="tray 1 done without its start"):
        j.state()
    k = ShiftJournal(tmp_path / "other.jsonl")
    two_trays(k)
    k.write("tray_done", tray=1, placed=[12], elsewhere=[])
    k.write("tray_start", tray=1, snapshot="again.json")
    k.write("tray_done", tray=1, placed=[13], elsewhere=[])
    with pytest.raises(ValueError, match="tray 1 done twice"):
        k.state()


def test_a_fruit_placed_on_two_trays_is_refused(tmp_path):
    j = ShiftJournal(tmp_path / "shift.jsonl")
    two_trays(j)
    j.write("tray_done", tray=1, placed=[10, 12], elsewhere=[])  # 10 left on tray 0
    with pytest.raises(ValueError, match="fruit 10 already ended in tray"):
        j.ledger()


def test_a_broken_line_before_the_last_is_an_error_and_unknown_events_are_refused(tmp_path):
    j = ShiftJournal(tmp_path / "shift.jsonl")
    with pytest.raises(ValueError, match="unknown shift event"):
        j.write("tray_swapped", tray=0)
    j.write("batch", fruit_ids=[1], seed=0)
    with open(j.path, "a") as f:
        f.write("not json\n")
    j.write("tray_start", tray=0, snapshot=None)
    with pytest.raises(ValueError, match="line 2 is not JSON"):
        j.read()


def test_a_resumed_tray_starts_after_the_attempts_it_started_after(tmp_path):
    j = ShiftJournal(tmp_path / "shift.jsonl")
    j.write("batch", fruit_ids=list(range(15)), seed=0)
    j.write("tray_start", tray=0, snapshot="tray_000.json", attempts=0)
    j.write("tray_done", tray=0, placed=list(range(11)), elsewhere=[])
    j.write("tray_start", tray=1, snapshot="tray_001.json", attempts=14)
    s = j.state()
    assert (s.next_tray, s.restart_from, s.attempts_before) == (1, str(tmp_path / "tray_001.json"), 14)
    attempts = tmp_path / "attempts.jsonl"
    attempts.write_text("".join(f'{{"index": {i}}}\n' for i in range(17)))
    assert cut_attempts(attempts, s.attempts_before) == 3
    assert [line for line in attempts.read_text().splitlines()][-1] == '{"index": 13}'
    with pytest.raises(ValueError, match="fewer than the 20"):
        cut_attempts(attempts, 20)


def test_restart_points_are_kept_relative_to_the_journal(tmp_path):
    j = ShiftJournal(tmp_path / "shift.jsonl")
    j.write("tray_start", tray=0, snapshot=str(tmp_path / "states" / "state_000.json"), attempts=0)
    j.write("tray_start", tray=0, snapshot="/elsewhere/state_001.json", attempts=0)
    kept = [e["snapshot"] for e in j.read()]
    assert kept == ["states/state_000.json", "/elsewhere/state_001.json"]  # only what lies within
    # Moved with its folder, the shift still finds its restart point.
    moved = tmp_path / "moved"
    moved.mkdir()
    (tmp_path / "shift.jsonl").rename(moved / "shift.jsonl")
    k = ShiftJournal(moved / "shift.jsonl")
    k.write("tray_start", tray=1, snapshot=str(moved / "states" / "state_002.json"), attempts=3)
    assert k.state().restart_from == str(moved / "states" / "state_002.json")


def test_a_shift_killed_between_a_trays_end_and_the_next_start_restarts_from_that_end(tmp_path):
    j = ShiftJournal(tmp_path / "shift.jsonl")
    j.write("batch", fruit_ids=list(range(15)), seed=0)
    j.write("tray_start", tray=0, snapshot="state_000.json", attempts=0)
    j.write("tray_done", tray=0, placed=list(range(11)), elsewhere=[], snapshot="state_001.json", attempts=13)
    s = j.state()
    # tray 0 stands as it was counted; the restart swaps it for tray 1 first
    swap_first = (1, str(tmp_path / "state_001.json"), True, 13)
    assert (s.next_tray, s.restart_from, s.restart_swap, s.attempts_before) == swap_first
    assert s.superseded == [] and [d["tray"] for d in s.trays_done] == [0]
    j.write("tray_start", tray=1, snapshot="state_002.json", attempts=13)
    s = j.state()
    again = (1, str(tmp_path / "state_002.json"), False, 13)
    assert (s.next_tray, s.restart_from, s.restart_swap, s.attempts_before) == again
    j.write("tray_done", tray=1, placed=[11, 12], elsewhere=[], snapshot="state_003.json", attempts=16)
    j.write("shift_done", locations={"13": "crate", "14": "crate"})
    s = j.state()
    assert s.finished and s.restart_from is None and s.attempts_before is None
