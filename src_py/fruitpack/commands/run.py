"""`fruitpack` subcommands: the picking loop in the simulation: one episode (demo), experiments and the table."""

from __future__ import annotations

import argparse
import json
import signal
import sys
from pathlib import Path

from fruitpack import paths
from fruitpack.commands.common import add_mount_offset, add_realism
from fruitpack.grasping.registry import GENERATORS
from fruitpack.sim.scene import LAYOUTS
from fruitpack.workcell import FRUIT_KINDS


def _stop_on_sigterm():
    """`kill` ends the running launch as Ctrl-C would, then exits."""

    def terminated(_signum, _frame):
        raise KeyboardInterrupt

    signal.signal(signal.SIGTERM, terminated)


def _demo(args: argparse.Namespace) -> int:
    from fruitpack.experiments.episode import attempt_line, metrics_table, run_episode

    _stop_on_sigterm()

    if args.seed >= 1_000_000:
        print("fruitpack demo: seeds from 1,000,000 up are training data; use one below", file=sys.stderr)
        return 1
    print(
        f"demo: {args.count} {args.fruit}s, seed {args.seed}, through sim.launch (log: {args.out}/roslaunch.log)",
        file=sys.stderr,
    )
    extra = []
    if args.hand_eye_calibration is not None:
        extra.append(f"hand_eye_calibration:={args.hand_eye_calibration.resolve()}")
    if args.mount_offset is not None:
        extra.append("true_mount_offset:=[" + ", ".join(f"{v:g}" for v in args.mount_offset) + "]")
    try:
        summary = run_episode(
            args.fruit,
            args.count,
            args.seed,
            args.out,
            gui=args.gui,
            timeout_s=args.minutes * 60,
            on_attempt=lambda a: print(attempt_line(a), flush=True),
            layout=args.layout,
            extra_args=extra,
            realism=args.realism,
        )
    except RuntimeError as err:
        print(f"fruitpack demo: {err}", file=sys.stderr)
        return 1
    print(metrics_table(summary))
    print(f"stop: {summary['stop_reason']}; results in {args.out}")
    if args.json:
        print(json.dumps(summary))
    if not summary["finished"]:
        print(f"fruitpack demo: {summary['stop_reason']}", file=sys.stderr)
        return 1
    return 0


def _experiment(args: argparse.Namespace) -> int:
    from fruitpack.experiments import Experiment, ExperimentSpec
    from fruitpack.experiments.episode import attempt_line
    from fruitpack.experiments.report import metric_lines
    from fruitpack.experiments.table import run_table

    show = sys.stderr if args.json else sys.stdout

    _stop_on_sigterm()

    def line(a):
        print(f"scene {a['scene']} (seed {a['seed']}) {attempt_line(a)}", file=show, flush=True)

    try:
        if args.table:
            table = run_table(
                args.out,
                quick=args.quick,
                seed=args.seed,
                jobs=args.jobs,
                on_attempt=line,
                minutes_per_scene=args.minutes,
                report_only=args.report_only,
                realism=args.realism,
                layout=args.table_layout,
            )
            print(json.dumps(table) if args.json else (args.out / "report.md").read_text())
            return 0
        spec = ExperimentSpec(
            fruit=args.fruit,
            scenes=args.scenes,
            count=args.count,
            seed=args.seed or 0,
            protocol=args.protocol,
            grasp=args.grasp,
            nbv=args.nbv == "on",
            collision_check=args.collision_check == "on",
            modified_score=args.modified_score == "on",
            minutes_per_scene=args.minutes,
            realism=args.realism,
        )
        summary = Experiment(spec, args.out, on_attempt=line).run(resume=args.resume, jobs=args.jobs)
    except (RuntimeError, ValueError) as err:
        print(f"fruitpack experiment: {err}", file=sys.stderr)
        return 1
    if args.json:
        print(json.dumps(summary))
    else:
        print("\n".join(metric_lines(summary)))
        print(f"report: {args.out / 'report.md'}")
    return 0


def _compare_tables(args: argparse.Namespace) -> int:
    from fruitpack.experiments.table_compare import compare_tables, markdown

    try:
        diffs = compare_tables(args.before, args.after)
    except ValueError as err:
        print(f"compare-tables: {err}", file=sys.stderr)
        return 1
    if args.json:
        rows = [
            {"row": d.row, "rate": d.rate, "before": list(d.before), "after": list(d.after)}
            | {"difference": d.difference, "interval": d.interval, "contains_zero": d.contains_zero}
            for d in diffs
        ]
        print(json.dumps({"rates": rows, "all_contain_zero": all(d.contains_zero for d in diffs)}))
    else:
        print(markdown(diffs, args.before.name, args.after.name))
    return 0


def _report(args: argparse.Namespace) -> int:
    from fruitpack.experiments.episode import read_jsonl
    from fruitpack.experiments.report import write_run_report

    path = args.dir / "attempts.jsonl"
    if not path.exists():
        print(f"fruitpack report: no attempts.jsonl in {args.dir}", file=sys.stderr)
        return 1
    attempts = read_jsonl(path)
    if not attempts:
        print(f"fruitpack report: {path} holds no attempts", file=sys.stderr)
        return 1
    report, summary = write_run_report(args.dir, attempts, args.fruit_present)
    print(json.dumps(summary) if args.json else f"{len(attempts)} attempts: {report}")
    return 0


def _shift(args: argparse.Namespace) -> int:
    from tqdm import tqdm

    from fruitpack.experiments.episode import attempt_line
    from fruitpack.experiments.shift import run_shift

    _stop_on_sigterm()
    if args.seed >= 1_000_000:
        print("fruitpack shift: seeds from 1,000,000 up are training data; use one below", file=sys.stderr)
        return 1
    if args.trays < 1 or not 1 <= args.per_tray <= 18:
        print("fruitpack shift: --trays must be >= 1 and --per-tray within [1, 18] (a tray's cells)", file=sys.stderr)
        return 2
    show = sys.stderr if args.json else sys.stdout
    bar = tqdm(total=args.trays * args.per_tray, unit="fruit", desc="shift", file=sys.stderr)

    def line(a):
        bar.update(int(a["placed"]))
        bar.write(f"tray {a.get('tray', 0)} {attempt_line(a)}", file=show)

    try:
        s = run_shift(
            args.fruit,
            args.count,
            args.seed,
            args.trays,
            args.out,
            realism=args.realism,
            per_tray=args.per_tray,
            timeout_s=args.minutes * 60,
            on_attempt=line,
            resume=args.resume,
            on_resume=lambda kept: bar.update(sum(bool(a["placed"]) for a in kept)),
            grading=args.grading,
        )
    except (RuntimeError, ValueError) as err:
        print(f"fruitpack shift: {err}", file=sys.stderr)
        return 1
    finally:
        bar.close()
    print(json.dumps(s) if args.json else (args.out / "report.md").read_text())
    if not s["finished"] or s["trays_completed"] < args.trays:
        print(f"fruitpack shift: {s['trays_completed']} of {args.trays} trays ({s['stop_reason']})", file=sys.stderr)
        return 1
    return 0


def register(sub) -> None:
    p = sub.add_parser("demo", help="the picking loop in simulation through sim.launch, until it ends")
    p.add_argument("--fruit", default="apple", choices=FRUIT_KINDS)
    p.add_argument("--count", type=int, default=15)
    p.add_argument("--seed", type=int, default=7)
    p.add_argument("--out", type=Path, default=paths.RESULTS_DIR / "demo")
    p.add_argument(
        "--layout",
        default="random",
        choices=LAYOUTS,
        help="walls: every fruit dropped against a crate wall; corners: into a corner; heap: onto one another; "
        "tray_full: a fruit in every tray cell as well; tray_one_free: in every one but the last",
    )
    p.add_argument("--minutes", type=float, default=45.0, help="wall-time limit of the episode")
    p.add_argument("--gui", action="store_true", help="open rviz and the MuJoCo viewer")
    p.add_argument(
        "--hand-eye-calibration",
        type=Path,
        default=None,
        help="the camera mount TF publishes (fruitpack calibrate-handeye's YAML); default the nominal one",
    )
    add_mount_offset(p, "the simulated camera's true mount = nominal * this (m, rad)")
    p.add_argument("--json", action="store_true")
    add_realism(p)
    p.set_defaults(handler=_demo)
    p = sub.add_parser(
        "experiment", help="scenes through the whole pipeline (sim.launch), a protocol, ablations, the thesis's table"
    )
    p.add_argument("--fruit", default="apple", choices=FRUIT_KINDS)
    p.add_argument("--scenes", type=int, default=1)
    p.add_argument("--count", type=int, default=15, help="fruit per scene")
    p.add_argument(
        "--seed",
        type=int,
        default=None,
        help="first scene seed (below 1,000,000; default 0, and "
        "100,000 for the benchmark table: SPEC's benchmark seeds)",
    )
    p.add_argument("--out", type=Path, default=paths.RESULTS_DIR / "experiment")
    p.add_argument(
        "--protocol",
        default="thesis",
        choices=["thesis", "vgn"],
        help="vgn: a scene also ends after two failed attempts in a row (VGN's clutter removal)",
    )
    p.add_argument(
        "--generator", dest="grasp", default="network", choices=sorted(GENERATORS), help="the grasp generator"
    )
    p.add_argument("--nbv", default="on", choices=["on", "off"])
    p.add_argument("--collision-check", dest="collision_check", default="on", choices=["on", "off"])
    p.add_argument("--modified-score", dest="modified_score", default="on", choices=["on", "off"])
    p.add_argument("--resume", action="store_true", help="keep the finished scenes in --out, run the others anew")
    p.add_argument("--jobs", type=int, default=1, help="scenes at once, each on its own ROS master")
    p.add_argument("--minutes", type=float, default=30.0, help="wall-time limit of one scene")
    p.add_argument("--table", action="store_true", help="the thesis's Table 5.1 (network and geometric rows) in --out")
    p.add_argument("--quick", action="store_true", help="with --table: one scene a row, at most 5 fruit")
    p.add_argument(
        "--table-layout",
        dest="table_layout",
        choices=["thesis", "benchmark"],
        default=None,
        help="with --table: the thesis's scenes, or the benchmark's (more scenes, the NBV-off and "
        "collision-check-off ablations; default: benchmark under --realism field)",
    )
    p.add_argument(
        "--report-only",
        action="store_true",
        help="with --table: run nothing, write the table of the scenes finished so far",
    )
    p.add_argument("--json", action="store_true")
    add_realism(p)
    p.set_defaults(handler=_experiment)
    p = sub.add_parser("report", help="the report of any run's attempts.jsonl (hardware runs too), in DIR/report.md")
    p.add_argument("dir", type=Path, help="a folder with attempts.jsonl (a demo's, an experiment scene's, the loop's)")
    p.add_argument("--fruit-present", dest="fruit_present", type=int, default=None, help="for clearance")
    p.add_argument("--json", action="store_true")
    p.set_defaults(handler=_report)
    p = sub.add_parser(
        "shift",
        help="trays one after another in simulation: swapped when full, the crate refilled, every fruit counted",
    )
    p.add_argument("--trays", type=int, required=True, help="trays to fill")
    p.add_argument("--fruit", default="apple", choices=FRUIT_KINDS)
    p.add_argument("--count", type=int, default=15, help="fruit in the crate at the start and at each refill")
    p.add_argument("--seed", type=int, required=True, help="the shift's first scene (refill k: seed + k)")
    p.add_argument("--per-tray", type=int, default=18, help="fruit a tray takes before it is swapped (its cells: 18)")
    p.add_argument("--out", type=Path, required=True)
    p.add_argument("--minutes", type=float, default=240.0, help="wall-time limit of the shift")
    p.add_argument(
        "--resume",
        action="store_true",
        help="go on with the killed shift in --out (the same options): its tray restarted from the tray's start",
    )
    p.add_argument(
        "--grading",
        action="store_true",
        help="each held fruit inspected and graded, rejects set aside in the reject bin (loop.grading)",
    )
    p.add_argument("--json", action="store_true")
    add_realism(p, default="field")
    p.set_defaults(handler=_shift)
    p = sub.add_parser(
        "compare-tables",
        help="two runs of one table (same seeds, two commits): each rate's difference and its interval",
    )
    p.add_argument("before", type=Path, help="the first table's --out folder")
    p.add_argument("after", type=Path, help="the second table's --out folder")
    p.add_argument("--json", action="store_true")
    p.set_defaults(handler=_compare_tables)
