"""The command line's shape: every subcommand has an example under its help that parses to it,
its help shows the defaults, and bad input exits non-zero with one line."""

import shlex
import subprocess
import sys

import pytest

from fruitpack.cli import EXAMPLES, build_parser, main


def subcommands():
    parser = build_parser()
    action = next(a for a in parser._actions if a.dest == "command")
    return parser, action.choices


def test_every_subcommand_has_an_example_that_parses_to_it():
    parser, choices = subcommands()
    assert set(EXAMPLES) == set(choices)
    for name, example in EXAMPLES.items():
        args = parser.parse_args(shlex.split(example)[1:])
        assert args.command == name and callable(args.handler), example


def test_help_shows_each_option_default_and_the_example():
    _, choices = subcommands()
    text = choices["demo"].format_help()
    assert "(default: 7)" in text and "(default: nominal)" in text
    assert "example: fruitpack demo" in " ".join(text.split())


def test_a_bad_value_exits_non_zero_with_one_line():
    out = subprocess.run(
        [sys.executable, "-m", "fruitpack.cli", "eval-grasps", "--generator", "nope"], capture_output=True, text=True
    )
    assert out.returncode == 2 and out.stderr.strip().splitlines() == [
        "fruitpack eval-grasps: argument --generator: invalid choice: 'nope' (choose from 'geometric', 'network', "
        "'all') (see fruitpack eval-grasps --help)"
    ]
    with pytest.raises(SystemExit) as exit_info:
        main(["demo", "--count", "many"])
    assert exit_info.value.code == 2


@pytest.mark.parametrize(
    "argv, option",
    [
        (["demo", "--fruit", "pear"], "--fruit"),
        (["experiment", "--fruit", "pear"], "--fruit"),
        (["experiment", "--generator", "magic"], "--generator"),
        (["experiment", "--protocol", "ycb"], "--protocol"),
        (["eval-nbv", "--fruit", "kiwi"], "--fruit"),
        (["sim-snapshot", "--fruit", "kiwi", "--out", "x"], "--fruit"),
        (["demo", "--layout", "pyramid"], "--layout"),
    ],
)
def test_every_name_an_option_takes_is_checked_before_anything_runs(argv, option):
    """A misspelt fruit, generator, protocol or layout ends the command at once with one line
    naming the option, instead of launching a sim that dies."""
    out = subprocess.run([sys.executable, "-m", "fruitpack.cli", *argv], capture_output=True, text=True, timeout=30)
    lines = out.stderr.strip().splitlines()
    assert out.returncode == 2 and len(lines) == 1 and f"argument {option}: invalid choice" in lines[0], out.stderr


def test_report_writes_any_runs_report_and_refuses_a_folder_without_attempts(tmp_path):
    """A hardware run's attempts.jsonl (no scenes, no sim truth): the metrics, the failures and
    the time per state in report.md, with the plots; no attempts.jsonl: exit 1, one line."""
    import json

    state = {"go_to_view": 2.0, "segment": 1.0, "execute_grasp": 3.0}
    lines = [
        {
            "placed": p,
            "closed": True,
            "held": True,
            "dropped": not p,
            "reason": "placed" if p else "dropped",
            "candidates_tried": 1,
            "planner_calls": 1,
            "planner_reached": 1,
            "views_used": 1,
            "sim_time_s": 6.0,
            "wall_s": 8.0,
            "state_wall_s": state,
            "state_sim_s": state,
            "frame_to_grasp_stages_ms": {"frame_age": 20.0, "segment": 80.0},
            "frame_to_grasp_ms": 100.0,
        }
        for p in (True, True, False)
    ]
    (tmp_path / "attempts.jsonl").write_text("".join(json.dumps(x) + "\n" for x in lines))
    out = subprocess.run(
        [sys.executable, "-m", "fruitpack.cli", "report", str(tmp_path), "--fruit-present", "4", "--json"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert out.returncode == 0, out.stderr
    summary = json.loads(out.stdout.strip().splitlines()[-1])
    assert summary["placed"] == 2 and summary["clearance"] == 0.5 and summary["failures"]["dropped"] == 1
    text = (tmp_path / "report.md").read_text()
    assert "| success per attempt | 66.7%" in text and "## Where an attempt's time went" in text
    assert "| segment | 80 |" in text and (tmp_path / "report" / "outcomes.png").stat().st_size > 0
    missing = subprocess.run(
        [sys.executable, "-m", "fruitpack.cli", "report", str(tmp_path / "none")], capture_output=True, text=True
    )
    assert missing.returncode == 1 and len(missing.stderr.strip().splitlines()) == 1
