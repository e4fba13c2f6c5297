"""`fruitpack shift` through the real pipeline (long tier, `make test-long`): two trays of one
fruit each in field realism, the second set down by the sim's packer a few mm and degrees from
the first. The loop must see the new tray, measure its grid again and fill it; every fruit is in
exactly one place at the end, and the placements are within their cells on the true trays."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("rospkg")

sys.path.insert(0, str(Path(__file__).parent))
from killed_run import lines, run_until  # noqa: E402

from fruitpack.experiments.shift_journal import ShiftJournal  # noqa: E402
from fruitpack.experiments.shift_operator import true_tray  # noqa: E402

SCENE = ("apple", 4, 11, "field")


def shift_cmd(out: Path, trays: int, per_tray: int, count: int, seed: int, minutes: int) -> list[str]:
    cmd = [sys.executable, "-m", "fruitpack.cli", "shift", "--trays", str(trays), "--per-tray", str(per_tray)]
    return cmd + ["--count", str(count), "--seed", str(seed), "--out", str(out), "--minutes", str(minutes)]


def test_a_two_tray_shift_fills_the_swapped_tray_and_accounts_for_every_fruit(tmp_path):
    out = tmp_path / "shift"
    cmd = [*shift_cmd(out, trays=2, per_tray=1, count=4, seed=11, minutes=20), "--json"]
    run = subprocess.run(cmd, capture_output=True, text=True, timeout=1500)
    assert run.returncode == 0, run.stderr[-3000:]
    s = json.loads(run.stdout.strip().splitlines()[-1])
    assert s["trays_completed"] == 2 and s["finished"] and s["accounting_balanced"]
    assert s["fruit_in"] == s["in_tray"] + s["rejected"] + s["left_in_crate"] + s["elsewhere"] == 4
    assert s["in_cells"] == 2 and s["out_of_cell"] == 0
    assert s["placement_error_mm"] < 20.0  # within a quarter of the 85 mm cell
    # The second tray lay elsewhere than the first (the swap), and the loop filled it there.
    t0, t1 = (true_tray(*SCENE, k) for k in (0, 1))
    assert 1e3 * np.linalg.norm(t1.center_xy - t0.center_xy) > 0.5 or abs(np.degrees(t1.yaw - t0.yaw)) > 0.3
    attempts = [json.loads(x) for x in (out / "attempts.jsonl").read_text().splitlines() if x.strip()]
    assert [a["tray"] for a in attempts if a["placed"]] == [0, 1]
    done = ShiftJournal(out / "shift.jsonl").state().trays_done
    assert [len(d["check"]["in_cells"]) for d in done] == [1, 1]
    assert (out / "report.md").exists() and (out / "placement_errors.png").exists()


def test_a_shift_killed_on_its_second_tray_resumes_from_that_trays_start_losing_and_doubling_nothing(tmp_path):
    out = tmp_path / "shift"
    cmd = shift_cmd(out, trays=2, per_tray=2, count=4, seed=11, minutes=20)
    # a kill during the second tray, after one of its attempts
    killed = run_until(
        cmd, tmp_path / "first.log", lambda: any(a.get("tray") == 1 for a in lines(out / "attempts.jsonl")), 1200
    )
    assert killed, f"no attempt on tray 1 before the shift ended:\n{(tmp_path / 'first.log').read_text()[-3000:]}"
    before = lines(out / "attempts.jsonl")
    tray0 = [a for a in before if a["tray"] == 0]
    state = ShiftJournal(out / "shift.jsonl").state()
    assert state.next_tray == 1 and state.restart_from and state.attempts_before == len(tray0), state

    done = subprocess.run([*cmd, "--resume", "--json"], capture_output=True, text=True, timeout=1500)
    assert done.returncode == 0, done.stderr[-3000:]
    s = json.loads(done.stdout.strip().splitlines()[-1])
    assert s["trays_completed"] == 2 and s["finished"] and s["accounting_balanced"], s
    assert s["fruit_in"] == s["in_tray"] + s["rejected"] + s["left_in_crate"] + s["elsewhere"]
    final = lines(out / "attempts.jsonl")
    assert final[: len(tray0)] == tray0, "tray 0's attempts are kept as they were"
    assert [a["index"] for a in final] == list(range(len(final))), "every attempt once"
    assert [a["tray"] for a in final if a["placed"]] == [0, 0, 1, 1]
    journal = ShiftJournal(out / "shift.jsonl").state()
    assert journal.superseded == [1] and [d["tray"] for d in journal.trays_done] == [0, 1]
    placed = [f for d in journal.trays_done for f in d["placed"]]
    assert len(placed) == len(set(placed)) == s["in_tray"], "no fruit counted on two trays"


def test_a_refilled_crate_put_back_2_cm_off_is_measured_and_its_fruit_picked(tmp_path):
    """Two trays of two apples from a crate of two: the second tray waits for a refill, which
    the sim's packer puts back 21 mm and 1.4 deg from workcell.yaml's pose (seed 15). The loop
    measures the crate from its top view and passes the pose to the planner and the grasp
    detector; the refill's apples fill tray 1."""
    import re

    from fruitpack.sim.continuation import refill_crate_offset
    from fruitpack.workcell import crate

    out = tmp_path / "shift"
    cmd = [*shift_cmd(out, trays=2, per_tray=2, count=2, seed=15, minutes=25), "--json"]
    run = subprocess.run(cmd, capture_output=True, text=True, timeout=1800)
    assert run.returncode == 0, run.stderr[-3000:]
    s = json.loads(run.stdout.strip().splitlines()[-1])
    assert s["trays_completed"] == 2 and s["accounting_balanced"], s
    log = (out / "roslaunch.log").read_text()
    found = re.findall(r"the crate measured at \(([-0-9.]+), ([-0-9.]+)\) m, ([-0-9.]+) deg", log)
    assert found, "the loop never passed a measured crate on"
    x, y, yaw = (float(v) for v in found[-1])
    off = refill_crate_offset("apple", 2, 15, 1)
    truth = crate().center_xy + off[:2]  # the refill's offset is about the crate's centre
    # the fit's own error (within 3 mm and 0.5 deg, test_crate_pose) plus the field profile's
    # camera mount off its calibration (2 mm and 0.3 deg per axis: about 3 mm on the crate)
    assert 1e3 * np.hypot(x - truth[0], y - truth[1]) < 6.0 and abs(yaw - np.degrees(off[2])) < 0.8, (found, truth)
    assert "planner: the workcell moved" in log and "grasp_detector: the workcell moved" in log
    done = ShiftJournal(out / "shift.jsonl").state().trays_done
    assert sorted(done[1]["placed"]) == [1000, 1001], done[1]["placed"]  # the refill's two
