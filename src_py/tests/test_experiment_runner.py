"""The experiment runner on a scripted episode: a run killed in its second scene and resumed
keeps the first scene as recorded, runs the second once, and counts every attempt once;
protocols and ablations reach the launch; a resume must ask for the same experiment."""

import json

import pytest

from fruitpack.experiments import Experiment, ExperimentSpec
from fruitpack.experiments.episode import read_jsonl, summarise_episode


class ScriptedEpisodes:
    """Episodes of `count` attempts (the last of each scene dropped); `kill_at` (scene seed,
    attempt) raises KeyboardInterrupt there, as a kill of the experiment would stop it."""

    def __init__(self, kill_at=None, worse_with=None):
        """worse_with: a launch argument whose scenes drop one fruit more."""
        self.kill_at, self.runs, self.args, self.worse_with = kill_at, [], [], worse_with

    def __call__(self, fruit, count, seed, out, timeout_s, on_attempt, extra_args, stop, realism):
        self.runs.append(seed)
        self.args.append(list(extra_args))
        out.mkdir(parents=True, exist_ok=True)
        lines = []
        dropped = 2 if self.worse_with in extra_args else 1
        for i in range(count):
            if self.kill_at == (seed, i):
                self.kill_at = None
                raise KeyboardInterrupt
            a = {
                "index": i,
                "view": "top",
                "target": i,
                "grasp_score": 0.9,
                "candidates_tried": 1,
                "held": True,
                "placed": i < count - dropped,
                "dropped": i >= count - dropped,
                "cell": i,
                "reason": "placed",
                "grip_width": 0.07,
                "views_used": 1,
                "sim_time_s": 20.0 + seed,
                "wall_s": 30.0,
                "closed": True,
                "planner_calls": 1,
                "planner_reached": 1,
                "run": len(self.runs),
                "state_wall_s": {"execute_dispose": 12.0, "segment": 2.0 + i},
                "state_sim_s": {"execute_dispose": 10.0, "segment": 2.0},
            }
            with open(out / "attempts.jsonl", "a") as f:
                f.write(json.dumps(a) + "\n")
            lines.append(a)
            on_attempt(a)
        # The sim's truth at the end: the placed fruit in their cells, the dropped one on the floor.
        fruit_truth = [
            {
                "id": a["target"],
                "kind": fruit,
                "location": "tray" if a["placed"] else "floor",
                "cell": [0, a["cell"]],
                "max_grip_force": 10.0,
                "left_crate": True,
                "impacts": [],
                "bruise_energy": 0.05,
                "bruise_events": 0,
            }
            for a in lines
        ]
        s = summarise_episode(lines, [{"event": "end", "fruit": fruit_truth}], fruit, count, seed, 100.0)
        s.update(finished=True, stop_reason="no graspable fruit from any view")
        (out / "summary.json").write_text(json.dumps(s))
        return s


def test_a_killed_experiment_resumes_without_losing_or_repeating_an_attempt(tmp_path):
    spec = ExperimentSpec(fruit="apple", scenes=3, count=4, seed=5)
    episodes = ScriptedEpisodes(kill_at=(6, 2))
    with pytest.raises(KeyboardInterrupt):
        Experiment(spec, tmp_path, episodes, progress=False).run()
    first = (tmp_path / "scene_000_seed_5" / "attempts.jsonl").read_bytes()
    top = read_jsonl(tmp_path / "attempts.jsonl")
    assert [(a["seed"], a["index"]) for a in top] == [(5, i) for i in range(4)] + [(6, 0), (6, 1)]

    summary = Experiment(spec, tmp_path, episodes, progress=False).run(resume=True)
    assert episodes.runs == [5, 6, 6, 7]  # the first scene is not run again
    assert (tmp_path / "scene_000_seed_5" / "attempts.jsonl").read_bytes() == first
    top = read_jsonl(tmp_path / "attempts.jsonl")
    assert [(a["seed"], a["index"]) for a in top] == [(s, i) for s in (5, 6, 7) for i in range(4)]
    assert {a["run"] for a in top if a["seed"] == 6} == {3}  # the second scene once, from its rerun
    assert summary["trials"] == 12 and summary["placed"] == 9 and summary["dropped"] == 3
    assert summary["success_rate"] == pytest.approx(0.75) and summary["clearance"] == pytest.approx(9 / 12)
    assert summary["scenes_finished"] == 3 and summary["fruit_present"] == 12
    assert summary["cycle_time_s"] == pytest.approx((4 * 25 + 4 * 26 + 4 * 27) / 9)
    assert (tmp_path / "report.md").exists() and (tmp_path / "report" / "outcomes.png").exists()
    # Where the time went, per state: wall means over the 12 attempts, the rest "between states".
    md = (tmp_path / "report.md").read_text()
    assert "| execute_dispose | 12.00 | 10.00 |" in md and "| segment | 3.50 | 2.00 |" in md
    assert "| between states | 14.50 | " in md and (tmp_path / "report" / "time_per_state.png").exists()
    # Resuming a finished experiment runs nothing and counts the same.
    again = Experiment(spec, tmp_path, episodes, progress=False).run(resume=True)
    assert episodes.runs == [5, 6, 6, 7] and again["trials"] == 12


def test_protocols_and_ablations_reach_the_launch_and_a_resume_must_match(tmp_path):
    episodes = ScriptedEpisodes()
    spec = ExperimentSpec(scenes=1, count=2, protocol="vgn", grasp="geometric", nbv=False, modified_score=False)
    s = Experiment(spec, tmp_path, episodes, progress=False).run()
    assert episodes.args[0] == [
        "generator:=geometric",
        "nbv:=false",
        "collision_check:=true",
        "modified_score:=false",
        "max_consecutive_failures:=2",
    ]
    assert s["vgn_success_rate_pct"] == pytest.approx(50.0) and s["vgn_percent_cleared_pct"] == pytest.approx(50.0)
    with pytest.raises(RuntimeError, match="already"):
        Experiment(spec, tmp_path, episodes, progress=False).run()
    with pytest.raises(RuntimeError, match="grasp differ"):
        Experiment(
            ExperimentSpec(scenes=1, count=2, protocol="vgn", nbv=False, modified_score=False),
            tmp_path,
            episodes,
            progress=False,
        ).run(resume=True)
    with pytest.raises(ValueError, match="protocol"):
        ExperimentSpec(protocol="clutter")
    with pytest.raises(ValueError, match="training"):
        ExperimentSpec(seed=999_999, scenes=2)


def test_the_table_has_every_row_of_the_thesis_for_both_grasps_and_resumes(tmp_path):
    from fruitpack.experiments.table import run_table

    episodes = ScriptedEpisodes()
    table = run_table(tmp_path, quick=True, episode=episodes, progress=False)
    rows = [(r["row"], r["grasp"]) for r in table["rows"]]
    assert rows == [
        (n, g) for g in ("network", "geometric") for n in ("apple", "orange", "banana", "apple without modified score")
    ]
    assert len(episodes.runs) == 8
    md = (tmp_path / "report.md").read_text()
    # the last of 5 dropped: 4 of 5 per attempt and per trial, each with its Wilson interval
    assert "| apple | network | 5 | 5 (1 of 1 scenes of 5) | 80.0% [37.6, 96.4] | 80.0% [37.6, 96.4] |" in md
    assert (
        "| 100.0% [56.6, 100.0] | 100.0% [56.6, 100.0] | - | 30.0 |" in md
    )  # no nudges field in the scripted attempts: '-'
    assert "| 8 scenes of 15 | 81.7% | 92.0% | 93.0% |" in md and "| 3 scenes of 4 | 27.0% |" in md
    assert "modified_score:=false" in episodes.args[3]
    # Every scripted row drops its last fruit at 30 s an attempt: every ablation changed nothing.
    assert "| apple: network - geometric | +0.0 | +0.0 | +0.0 | +0.0 | +0.0 |" in md
    assert "| geometric: modified score - without | +0.0 |" in md
    assert (table["trials"], table["wall_per_attempt_s"]) == (38, 30.0)  # banana rows have 4 fruit
    assert "38 trials, **30.0 s of wall time per attempt**" in md
    run_table(tmp_path, quick=True, episode=episodes, progress=False)
    assert len(episodes.runs) == 8, "a finished table runs nothing again"


def test_a_table_run_in_parts_reports_the_scenes_finished_so_far(tmp_path):
    from fruitpack.experiments.table import run_table

    episodes = ScriptedEpisodes(kill_at=(0, 2))  # the first row's only scene killed at its third attempt
    with pytest.raises(KeyboardInterrupt):
        run_table(tmp_path, quick=True, episode=episodes, progress=False)
    table = run_table(tmp_path, quick=True, episode=episodes, progress=False, report_only=True)
    assert len(episodes.runs) == 1, "report_only runs nothing"
    first = table["rows"][0]
    assert (first["row"], first["grasp"], first["scenes_finished"], first["trials"]) == ("apple", "network", 0, 0)
    assert all(r["scenes_finished"] == 0 for r in table["rows"])
    assert "| apple | network | 0 | 0 (0 of 1 scenes of 5) | - |" in (tmp_path / "report.md").read_text()
    run_table(tmp_path, quick=True, episode=episodes, progress=False)  # the rest, resumed
    table = run_table(tmp_path, quick=True, episode=episodes, progress=False, report_only=True)
    assert [r["scenes_finished"] for r in table["rows"]] == [1] * 8 and len(episodes.runs) == 9


def test_each_finished_scene_records_the_code_it_ran_on(tmp_path, monkeypatch):
    import fruitpack.experiments.runner as runner

    versions = iter(["abc1234", "def5678+changes"])
    monkeypatch.setattr(runner, "code_version", lambda: next(versions))
    spec = ExperimentSpec(fruit="apple", scenes=2, count=2, seed=0)
    summary = Experiment(spec, tmp_path, ScriptedEpisodes(), progress=False).run()
    assert [s["code"] for s in summary["scenes"]] == ["abc1234", "def5678+changes"]
    assert summary["code"] == ["abc1234", "def5678+changes"]
    assert "`abc1234`, `def5678+changes`" in (tmp_path / "report.md").read_text()


def test_code_version_names_the_latest_commit_that_changed_code():
    import subprocess

    from fruitpack.paths import REPO_ROOT, code_version

    def git(*args):
        return subprocess.run(["git", "-C", str(REPO_ROOT), *args], capture_output=True, text=True).stdout.strip()

    version = code_version().split("+")[0]
    assert version == git("log", "-1", "--format=%h", "--", ".", ":!results", ":!*.md")
    # every commit after it touched only results/ or Markdown
    later = git("diff", "--name-only", version, "HEAD").split()
    assert all(f.startswith("results/") or f.endswith(".md") for f in later), later


def test_the_benchmark_table_runs_the_ablations_on_benchmark_seeds_and_pairs_rows(tmp_path):
    from fruitpack.experiments.table import run_table

    episodes = ScriptedEpisodes(worse_with="nbv:=false")
    table = run_table(tmp_path, quick=True, episode=episodes, progress=False, realism="field")
    assert table["layout"] == "benchmark" and table["seed"] == 100_000 and table["realism"] == "field"
    rows = [(r["row"], r["grasp"]) for r in table["rows"]]
    assert ("apple, next-best-view off", "network") in rows and ("apple, collision check off", "network") in rows
    assert ("apple, next-best-view off", "geometric") not in rows
    assert len(episodes.runs) == 10 and set(episodes.runs) == {100_000}
    nbv_off = next(a for a, r in zip(episodes.args, rows) if r[0] == "apple, next-best-view off")
    assert "nbv:=false" in nbv_off and "collision_check:=true" in nbv_off
    # The scripted NBV-off row drops two of its 5 fruit, every other row one: +20 points on 1 scene.
    paired = {p["comparison"]: p for p in table["paired"]}
    nbv = paired["apple: next-best-view on - off"]
    assert nbv["scenes"] == 1 and nbv["success_per_attempt"] == pytest.approx(0.2)
    assert nbv["clearance"] == pytest.approx(0.2) and nbv["clearance_ci95"] == pytest.approx([0.2, 0.2])
    assert paired["apple: network - geometric"]["success_per_attempt"] == 0.0
    md = (tmp_path / "report.md").read_text()
    assert "realism `field`, benchmark layout" in md and "## Paired comparisons" in md
