"""`fruitpack experiment` through the real pipeline, killed during its second scene and resumed:
the first scene's attempts are unchanged, the second scene is complete once, and the summary
counts every attempt exactly once."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("rospkg")

sys.path.insert(0, str(Path(__file__).parent))
from killed_run import lines, run_until  # noqa: E402

LIMIT_S = 900.0


def experiment(out, *extra):
    return [
        sys.executable,
        "-m",
        "fruitpack.cli",
        "experiment",
        "--fruit",
        "apple",
        "--scenes",
        "2",
        "--count",
        "2",
        "--seed",
        "11",
        "--minutes",
        "8",
        "--out",
        str(out),
        *extra,
    ]


def test_an_experiment_killed_in_its_second_scene_resumes_with_every_attempt_once(tmp_path):
    out = tmp_path / "exp"
    # a kill during the second scene
    killed = run_until(
        experiment(out),
        tmp_path / "first.log",
        lambda: any(a["scene"] == 1 for a in lines(out / "attempts.jsonl")),
        LIMIT_S,
    )
    assert killed, (
        f"the second scene gave no attempt in {LIMIT_S:.0f} s:\n{(tmp_path / 'first.log').read_text()[-3000:]}"
    )
    first_scene = next(out.glob("scene_000_*"))
    recorded = (first_scene / "attempts.jsonl").read_bytes()
    first_lines = [a for a in lines(out / "attempts.jsonl") if a["scene"] == 0]
    assert json.loads((first_scene / "summary.json").read_text())["finished"]
    assert not (next(out.glob("scene_001_*")) / "roslaunch.pid").exists(), "the killed run ended its launch"

    done = subprocess.run(experiment(out, "--resume", "--json"), capture_output=True, text=True, timeout=LIMIT_S)
    assert done.returncode == 0, done.stderr[-3000:]
    summary = json.loads(done.stdout.strip().splitlines()[-1])
    assert (first_scene / "attempts.jsonl").read_bytes() == recorded, "the first scene is kept as recorded"
    final = lines(out / "attempts.jsonl")
    assert [a for a in final if a["scene"] == 0] == first_lines
    second = [a for a in final if a["scene"] == 1]
    assert [a["index"] for a in second] == list(range(len(second))) and second, "the second scene once, complete"
    assert summary["scenes_finished"] == 2
    closed = [a for a in final if a.get("closed", True)]
    assert summary["trials"] == len(closed) and summary["placed"] == sum(a["placed"] for a in closed)
    assert (out / "report.md").exists()
