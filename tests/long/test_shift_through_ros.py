"""`fruitpack shift` through the real pipeline (long tier, `make test-long`): two trays of one
fruit each in field realism, the second set down by the sim's packer a few mm and degrees from
the first. The loop must see the new tray, measure its grid again and fill it; every fruit is in
exactly one place at the end, and the placements are within their cells on the true trays."""

import json
import subprocess
import sys

import numpy as np
import pytest

pytest.importorskip("rospkg")

from fruitpack.experiments.shift_journal import ShiftJournal  # noqa: E402
from fruitpack.experiments.shift_operator import true_tray  # noqa: E402

SCENE = ("apple", 4, 11, "field")


def test_a_two_tray_shift_fills_the_swapped_tray_and_accounts_for_every_fruit(tmp_path):
    out = tmp_path / "shift"
    cmd = [sys.executable, "-m", "fruitpack.cli", "shift", "--trays", "2", "--per-tray", "1", "--count", "4"]
    cmd += ["--seed", "11", "--out", str(out), "--minutes", "20", "--json"]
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
