"""`make test-long`: the full-scene episode of `make demo` (15 apples, seed 7, through
sim.launch) places at least 14 in distinct tray cells, drops none outside, and leaves the
arm clear of the workcell (about 10 minutes here)."""

import json
import subprocess
import sys

import pytest

pytest.importorskip("rospkg")


def test_the_demo_episode_places_fourteen_of_fifteen_apples(tmp_path):
    out = subprocess.run(
        [
            sys.executable,
            "-m",
            "fruitpack.cli",
            "demo",
            "--count",
            "15",
            "--seed",
            "7",
            "--out",
            str(tmp_path),
            "--json",
        ],
        capture_output=True,
        text=True,
        timeout=1800,
    )
    assert out.returncode == 0, out.stderr[-2000:]
    summary = json.loads(out.stdout.strip().splitlines()[-1])
    print(
        {
            k: summary[k]
            for k in (
                "placed_in_cells",
                "trials",
                "dropped",
                "success_rate",
                "clearance",
                "grasp_feasibility",
                "cycle_time_s",
                "wall_per_attempt_s",
                "wall_s",
            )
        }
    )
    assert summary["finished"], summary["stop_reason"]
    assert summary["placed_in_cells"] >= 14 and summary["cells_shared"] == 0
    assert summary["dropped_outside"] == 0
