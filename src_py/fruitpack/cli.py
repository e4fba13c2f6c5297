"""The `fruitpack` command line: one entry point, one subcommand per task.

Subcommands that measure something take ``--json`` and then print one JSON object as the
last line of standard output (SPEC "Machine-readable output"); progress goes to stderr.
"""

from __future__ import annotations

import argparse
import json
import signal
import sys
from collections.abc import Callable
from pathlib import Path

from fruitpack import __version__, paths
from fruitpack.datasets import GRASP_SEED_START

Handler = Callable[[argparse.Namespace], int]


def _gen_urdf(args: argparse.Namespace) -> int:
    from fruitpack.robot import load_gripper_params, load_robot_params
    from fruitpack.robot.urdf import build_urdf

    text = build_urdf(load_robot_params(), load_gripper_params())
    out = paths.URDF_PATH if args.out is None else args.out
    if args.check:
        current = out.read_text() if out.exists() else ""
        if current != text:
            print(f"{out} is stale: run `fruitpack gen-urdf`", file=sys.stderr)
            return 1
        print(f"{out} is up to date")
        return 0
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(text)
    print(f"wrote {out}")
    return 0


def _info(args: argparse.Namespace) -> int:
    import numpy

    from fruitpack import _core

    kin = _core.RobotKinematics.from_file(str(paths.URDF_PATH))
    info = {
        "version": __version__,
        "repo": str(paths.REPO_ROOT),
        "urdf": str(paths.URDF_PATH),
        "joints": kin.joint_names,
        "numpy": numpy.__version__,
    }
    if args.json:
        print(json.dumps(info))
    else:
        for key, value in info.items():
            print(f"{key}: {value}")
    return 0


def _bench(args: argparse.Namespace) -> int:
    from fruitpack.bench import run_benchmarks

    result = run_benchmarks(args.names)
    if not args.json:
        for name, figures in result["benchmarks"].items():
            print(f"{name}: {figures}")
        if not result["benchmarks"]:
            print("no benchmarks exist yet")
    if args.json:
        print(json.dumps(result))
    return 0


def _sim_snapshot(args: argparse.Namespace) -> int:
    from fruitpack.sim.snapshot import take_snapshot

    print(f"building and settling {args.count} {args.fruit} (seed {args.seed})", file=sys.stderr)
    result = take_snapshot(args.fruit, args.count, args.seed, args.out, ideal_depth=args.ideal_depth)
    if args.json:
        print(json.dumps(result))
    else:
        for key, value in result.items():
            print(f"{key}: {value}")
        print(f"wrote {args.out}")
    return 0


def _gen_yolo_data(args: argparse.Namespace) -> int:
    from fruitpack.datasets.yolo import generate

    summary = generate(args.images, args.seed, args.out)
    print(
        json.dumps(summary)
        if args.json
        else f"wrote {summary['images']} images, {summary['instances']} instances to {args.out}"
    )
    return 0


def _gen_grasp_data(args: argparse.Namespace) -> int:
    from fruitpack.datasets.grasps import generate

    summary = generate(args.scenes, args.seed, args.out, workers=args.jobs, budget_s=args.minutes * 60)
    print(
        json.dumps(summary)
        if args.json
        else f"wrote {summary['samples']} samples from {summary['scenes']} "
        f"scenes to {args.out}; label precision {summary['label_precision']} over {summary['trials']} trials"
    )
    return 0


def _train_grasp(args: argparse.Namespace) -> int:
    from fruitpack.training.grasp import train_grasp

    result = train_grasp(args)
    print(json.dumps(result) if args.json else f"shipped {result['weights']}: {result['summary']}")
    return 0


def _train_yolo(args: argparse.Namespace) -> int:
    from fruitpack.training.yolo import train, write_card

    if args.card_only:
        result = write_card(args.models_dir)
        print(json.dumps(result) if args.json else f"rewrote the model card in {args.models_dir}")
        return 0
    record = train(
        args.images, args.seed, args.imgsz, args.hours, args.epochs, args.batch, args.jobs, args.work, args.models_dir
    )
    print(
        json.dumps(record)
        if args.json
        else f"trained {record['model']} at {record['imgsz']} px: "
        f"val mask mAP50 {record['val']['val_mask_map50']:.3f}, shipped in {args.models_dir}"
    )
    return 0


def _eval_segmentation(args: argparse.Namespace) -> int:
    from fruitpack.evaluation.segmentation import evaluate
    from fruitpack.vision.segmentation import make_segmenter

    try:
        segmenter = make_segmenter(args.backend, args.model)
        result = evaluate(segmenter, args.images, args.seed, args.out, realism=args.realism)
    except (FileNotFoundError, ValueError, RuntimeError) as err:
        print(f"eval-segmentation: {err}", file=sys.stderr)
        return 1
    if args.json:
        print(json.dumps(result))
    else:
        print(
            f"{result['images']} images: mask mAP50 {result['mask_map50']:.3f}, mAP50-95 "
            f"{result['mask_map50_95']:.3f}, median IoU {result['median_iou']:.3f}, IoU >= 0.8 "
            f"{result['share_visible_iou80']:.1%} of {result['visible_instances']} fruit >= 70% visible, "
            f"{result['latency_ms']:.1f} ms an image (report in {args.out})"
        )
    return 0


def _ros_calibration():
    """fruitpack_ros.calibration (the catkin workspace's Python), or RuntimeError saying what to source."""
    try:
        from fruitpack_ros import calibration
    except ImportError as err:
        raise RuntimeError(f"ROS is not available ({err}): use --sim, or source env.sh after make setup") from err
    return calibration


def _calibrate_handeye(args: argparse.Namespace) -> int:
    from fruitpack.config import load_config

    try:
        if args.sim and not args.verify:
            from fruitpack.calibration.run import calibrate_in_sim

            result = calibrate_in_sim(args)
        else:
            ros = _ros_calibration()
            if args.verify:
                from fruitpack.workcell import view_pose

                view = load_config()["loop"]["grid_view"]
                result = ros.verify_grid_through_ros(view, view_pose(view), args.timeout)
            else:
                result = ros.calibrate_through_ros(
                    args.samples,
                    args.method,
                    args.out,
                    args.timeout,
                    args.manual,
                    lambda line: print(line, file=sys.stderr, flush=True),
                )
    except (ValueError, RuntimeError, TimeoutError) as err:  # DegenerateSamples is a ValueError
        print(f"calibrate-handeye: {err}", file=sys.stderr)
        return 1
    if args.json:
        print(json.dumps(result))
    elif args.verify:
        print(
            f"{result['cells']} tray cells seen from the {result['view']} view: {result['mean_mm']:.2f} mm on "
            f"average and {result['max_mm']:.2f} mm at most from workcell.yaml's, {result['max_deg']:.2f} deg"
        )
    else:
        line = (
            f"{result['method']}: {result['samples']} samples, residual {result['residual_mm']:.2f} mm "
            f"{result['residual_deg']:.3f} deg"
        )
        if "error_mm" in result:
            line += (
                f"; against the sim's true mount {result['error_mm']:.2f} mm {result['error_deg']:.3f} deg "
                f"(nominal was {result['nominal_error_mm']:.2f} mm {result['nominal_error_deg']:.3f} deg)"
            )
        print(line + f"; wrote {result['yaml']}")
    return 0


def _check_hw_launch(args: argparse.Namespace) -> int:
    from fruitpack.launch_check import check

    try:
        result = check(args.controller, args.robot_ip)
    except (ValueError, RuntimeError, ImportError) as err:
        print(f"check-hw-launch: {err}", file=sys.stderr)
        return 1
    if args.json:
        print(json.dumps(result))
    elif result["missing"]:
        print(f"{result['launch']} cannot start here: missing")
        for m in result["missing"]:
            print(f"  {m['package']}: {m['from']}")
    else:
        print(f"{result['launch']} passes roslaunch's check; nodes: {' '.join(result['nodes'])}")
    return 1 if result["missing"] else 0


def _eval_grasps(args: argparse.Namespace) -> int:
    from fruitpack.evaluation.grasps import evaluate

    try:
        result = evaluate(
            args.fruit, args.scenes, args.seed, args.generator, args.perception, args.out, realism=args.realism
        )
    except (FileNotFoundError, ValueError, RuntimeError) as err:
        print(f"eval-grasps: {err}", file=sys.stderr)
        return 1
    if args.json:
        print(json.dumps(result))
    else:
        print(
            f"{result['generator']} on {result['scenes']} {result['fruit']} scenes: success "
            f"{result['success_rate']:.0%}, no grasp {result['no_grasp_rate']:.0%}, "
            f"{result['mean_candidates']:.0f} candidates, {result['inference_ms']:.0f} ms ({result['reasons']})"
        )
    return 0


def _eval_nbv(args: argparse.Namespace) -> int:
    from fruitpack.evaluation.nbv import evaluate
    from fruitpack.nbv import load_nbv_settings

    overrides = {
        k: v
        for k, v in (
            ("method", args.method),
            ("normalisation", args.normalisation),
            ("z_buffer", args.z_buffer),
            ("min_gain", args.min_gain),
        )
        if v is not None
    }
    try:
        result = evaluate(
            args.fruit,
            args.scenes,
            args.seed,
            grasps=not args.no_grasps,
            out=args.out,
            settings=load_nbv_settings(**overrides),
            realism=args.realism,
        )
    except (FileNotFoundError, ValueError, RuntimeError) as err:
        print(f"eval-nbv: {err}", file=sys.stderr)
        return 1
    if args.json:
        print(json.dumps(result))
    else:
        grasps = (
            ""
            if args.no_grasps
            else (
                f", grasp success {result['success_without_nbv']:.0%} without NBV, "
                f"{result['success_with_nbv']:.0%} with"
            )
        )
        print(
            f"{result['scenes']} {result['fruit']} scenes: target coverage {result['coverage_before']:.3f} -> "
            f"{result['coverage_after']:.3f} ({result['coverage_gain']:+.3f}) after one view{grasps}; "
            f"{result['above_min_gain']} choices by gain, {result['latency_ms']:.1f} ms (report in {args.out})"
        )
    return 0


def _eval_tracking(args: argparse.Namespace) -> int:
    from fruitpack.motion_tracking import evaluate

    try:
        result = evaluate(args.grasps, args.seed, out=args.out)
    except (ValueError, RuntimeError) as err:
        print(f"eval-tracking: {err}", file=sys.stderr)
        return 1
    if args.json:
        print(json.dumps(result))
        return 0
    for s in result["settings"]:
        dev = s["line_deviation_mm"].get("grasp", {})
        print(
            f"{s['setting']}: feasible {s['feasible']}; approach off its line {dev.get('median', 0):.1f} mm median, "
            f"{dev.get('p95', 0):.1f} p95, {dev.get('max', 0):.1f} max; mean seconds "
            + ", ".join(f"{k} {v:.2f}" for k, v in s["mean_duration_s"].items())
        )
    print(f"(report in {args.out})")
    return 0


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


def _add_realism(p: argparse.ArgumentParser) -> None:
    from fruitpack.sim.realism import REALISMS

    p.add_argument(
        "--realism",
        default="nominal",
        choices=REALISMS,
        help="the simulated cell: nominal (its description files) or field (true poses, sensors and "
        "fruit drawn per scene, fruitpack_sim/config/realism.yaml)",
    )


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="fruitpack", description=__doc__.splitlines()[0])
    parser.add_argument("--version", action="version", version=f"fruitpack {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")

    p = sub.add_parser("gen-urdf", help="generate the Panda URDF from the description YAMLs")
    p.add_argument("--out", type=Path, default=None, help="output file (default: the description package's)")
    p.add_argument("--check", action="store_true", help="only check that the file is up to date")
    p.set_defaults(handler=_gen_urdf)

    p = sub.add_parser("info", help="versions, paths and the robot's joints")
    p.add_argument("--json", action="store_true")
    p.set_defaults(handler=_info)

    p = sub.add_parser("sim-snapshot", help="build and settle a scene, render the top view, write it out")
    p.add_argument("--fruit", default="apple", help="apple, orange, lemon, peach or banana")
    p.add_argument("--count", type=int, default=15)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", type=Path, required=True, help="output folder")
    p.add_argument("--ideal-depth", action="store_true", help="render depth without the sensor model")
    p.add_argument("--json", action="store_true")
    p.set_defaults(handler=_sim_snapshot)

    p = sub.add_parser("gen-yolo-data", help="segmentation training images from the simulation (YOLO-seg labels)")
    p.add_argument("--images", type=int, required=True)
    p.add_argument("--seed", type=int, default=1_000_000, help="first scene seed (training seeds start at 1,000,000)")
    p.add_argument("--out", type=Path, required=True)
    p.add_argument("--json", action="store_true")
    p.set_defaults(handler=_gen_yolo_data)

    p = sub.add_parser("gen-grasp-data", help="grasp network training data: labelled partial clouds of crate scenes")
    p.add_argument("--scenes", type=int, required=True)
    p.add_argument("--seed", type=int, default=GRASP_SEED_START, help="first scene seed (from 1,200,000)")
    p.add_argument("--out", type=Path, required=True)
    p.add_argument("--jobs", type=int, default=2, help="worker processes")
    p.add_argument("--minutes", type=float, default=60.0, help="wall-time budget; stops early when reached")
    p.add_argument("--json", action="store_true")
    p.set_defaults(handler=_gen_grasp_data)

    p = sub.add_parser("train-grasp", help="generate grasp data, train the grasp network on CPU, ship it to models/")
    p.add_argument("--scenes", type=int, default=560)
    p.add_argument("--seed", type=int, default=GRASP_SEED_START)
    p.add_argument("--data-minutes", type=float, default=35.0)
    p.add_argument("--train-minutes", type=float, default=65.0)
    p.add_argument("--batch", type=int, default=8)
    p.add_argument("--jobs", type=int, default=2)
    p.add_argument("--work", type=Path, default=paths.REPO_ROOT / "build" / "train-grasp")
    p.add_argument("--models-dir", type=Path, default=paths.MODELS_DIR)
    p.add_argument("--skip-data", action="store_true", help="train on the data already in --work/data")
    p.add_argument(
        "--card-only",
        action="store_true",
        help="only rewrite models/grasp_net.md from the training record and models/grasp_net_eval/",
    )
    p.add_argument("--json", action="store_true")
    p.set_defaults(handler=_train_grasp)

    p = sub.add_parser("train-yolo", help="generate data, train YOLOv8-seg from scratch, export ONNX to models/")
    p.add_argument("--images", type=int, default=1600)
    p.add_argument("--seed", type=int, default=1_000_000)
    p.add_argument("--imgsz", type=int, default=416)
    p.add_argument(
        "--hours",
        type=float,
        default=1.75,
        help="training wall-time budget (0: use --epochs); data generation adds about 7 min",
    )
    p.add_argument("--epochs", type=int, default=100)
    p.add_argument("--batch", type=int, default=16)
    p.add_argument("--jobs", type=int, default=2, help="data-generation processes and loader workers")
    p.add_argument("--work", type=Path, default=paths.REPO_ROOT / "build" / "train-yolo")
    p.add_argument("--models-dir", type=Path, default=paths.MODELS_DIR)
    p.add_argument("--card-only", action="store_true", help="only re-evaluate the shipped model and rewrite its card")
    p.add_argument("--json", action="store_true")
    p.set_defaults(handler=_train_yolo)

    p = sub.add_parser("eval-segmentation", help="the segmentation model on held-out generated images")
    p.add_argument("--images", type=int, default=200)
    p.add_argument("--seed", type=int, default=0, help="first scene seed (below 1,000,000: never in training)")
    p.add_argument("--backend", default="onnx", choices=["onnx", "ultralytics"])
    p.add_argument("--model", type=Path, default=None, help="model file (default: the shipped one)")
    p.add_argument("--out", type=Path, default=paths.RESULTS_DIR / "eval_segmentation")
    p.add_argument("--json", action="store_true")
    _add_realism(p)
    p.set_defaults(handler=_eval_segmentation)

    p = sub.add_parser(
        "calibrate-handeye",
        help="hand-eye calibration from board views (in the sim, or through a running calibration node)",
    )
    p.add_argument("--sim", action="store_true", help="in-process simulation (no ROS) with a perturbed true mount")
    p.add_argument("--seed", type=int, default=0, help="--sim: the sample poses' (and a random mount offset's) seed")
    p.add_argument("--samples", type=int, default=15)
    p.add_argument("--method", default="tsai", choices=["tsai", "park", "horaud", "andreff", "daniilidis"])
    p.add_argument(
        "--mount-offset",
        type=float,
        nargs=6,
        metavar=("X", "Y", "Z", "ROLL", "PITCH", "YAW"),
        default=None,
        help="--sim: true mount = nominal * this (m, rad); default random, a few mm and deg",
    )
    p.add_argument("--manual", action="store_true", help="ROS: the operator moves the arm; Enter takes a sample")
    p.add_argument("--timeout", type=float, default=60.0, help="ROS: seconds to wait for each service call")
    p.add_argument(
        "--verify",
        action="store_true",
        help="ROS, no calibration: on a running pipeline with the grid "
        "detector, compare the tray cells it places in world with workcell.yaml's",
    )
    p.add_argument("--out", type=Path, default=paths.RESULTS_DIR / "calibration" / "hand_eye_calibration.yaml")
    p.add_argument("--json", action="store_true")
    p.set_defaults(handler=_calibrate_handeye)

    p = sub.add_parser(
        "check-hw-launch", help="the packages hw.launch needs that this machine lacks, then roslaunch's own check of it"
    )
    p.add_argument("--controller", default="guarded", choices=["guarded", "plain"])
    p.add_argument("--robot-ip", default="172.16.0.2", help="only to fill the launch's required argument")
    p.add_argument("--json", action="store_true")
    p.set_defaults(handler=_check_hw_launch)

    p = sub.add_parser("eval-grasps", help="grasp generators on fresh scenes, executed with a free-floating hand")
    p.add_argument("--fruit", default="apple")
    p.add_argument("--scenes", type=int, default=100)
    p.add_argument("--seed", type=int, default=0, help="first scene seed (below 1,000,000)")
    p.add_argument("--generator", default="network", help="network | geometric")
    p.add_argument(
        "--perception",
        default="model",
        choices=["model", "truth"],
        help="segmentation by the shipped model, or the sim's true masks (isolates grasping)",
    )
    p.add_argument("--out", type=Path, default=paths.RESULTS_DIR / "eval_grasps")
    p.add_argument("--json", action="store_true")
    _add_realism(p)
    p.set_defaults(handler=_eval_grasps)

    p = sub.add_parser("eval-nbv", help="one next-best-view step on scenes whose top view occludes the target partly")
    p.add_argument("--fruit", default="apple")
    p.add_argument("--scenes", type=int, default=30)
    p.add_argument("--seed", type=int, default=0, help="first scene seed (below 1,000,000)")
    p.add_argument(
        "--method",
        choices=["empty_pixels", "rear_side"],
        help="the gain: empty pixels of the target's "
        "box (thesis eq. 3.6) or where its rear side shows (default: fruitpack.yaml's nbv.method)",
    )
    p.add_argument(
        "--normalisation",
        choices=["image", "box"],
        help="the gain over w * h or over the target's box (default: fruitpack.yaml's nbv.normalisation)",
    )
    p.add_argument(
        "--z-buffer",
        dest="z_buffer",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="points behind the target do not count as seen (default: fruitpack.yaml)",
    )
    p.add_argument("--min-gain", type=float, help="default: perception.min_information_gain")
    p.add_argument("--no-grasps", action="store_true", help="coverage only, no grasp trials")
    p.add_argument("--out", type=Path, default=paths.RESULTS_DIR / "eval_nbv")
    p.add_argument("--json", action="store_true")
    _add_realism(p)
    p.set_defaults(handler=_eval_nbv)

    p = sub.add_parser(
        "eval-tracking",
        help="the controller following planned grasps, disposes and returns on an "
        "ideal arm: straight-line deviation and duration per planner setting",
    )
    p.add_argument("--grasps", type=int, default=100)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", type=Path, default=paths.RESULTS_DIR / "eval_tracking")
    p.add_argument("--json", action="store_true")
    p.set_defaults(handler=_eval_tracking)

    p = sub.add_parser(
        "experiment", help="scenes through the whole pipeline (sim.launch), a protocol, ablations, the thesis's table"
    )
    p.add_argument("--fruit", default="apple", help="apple, orange, banana, lemon or peach")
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
    p.add_argument("--grasp", default="network", choices=["network", "geometric"])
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
    _add_realism(p)
    p.set_defaults(handler=_experiment)

    p = sub.add_parser("bench", help="run the benchmarks (all, or those named)")
    p.add_argument("names", nargs="*", help="benchmark names (default: all)")
    p.add_argument("--json", action="store_true")
    p.set_defaults(handler=_bench)

    p = sub.add_parser("demo", help="the picking loop in simulation through sim.launch, until it ends")
    p.add_argument("--fruit", default="apple", help="apple, orange, lemon, peach or banana")
    p.add_argument("--count", type=int, default=15)
    p.add_argument("--seed", type=int, default=7)
    p.add_argument("--out", type=Path, default=paths.RESULTS_DIR / "demo")
    p.add_argument(
        "--layout",
        default="random",
        choices=["random", "walls", "corners"],
        help="walls: every fruit dropped against a crate wall; corners: into a corner",
    )
    p.add_argument("--minutes", type=float, default=45.0, help="wall-time limit of the episode")
    p.add_argument("--gui", action="store_true", help="open rviz and the MuJoCo viewer")
    p.add_argument(
        "--hand-eye-calibration",
        type=Path,
        default=None,
        help="the camera mount TF publishes (fruitpack calibrate-handeye's YAML); default the nominal one",
    )
    p.add_argument(
        "--mount-offset",
        type=float,
        nargs=6,
        metavar=("X", "Y", "Z", "ROLL", "PITCH", "YAW"),
        default=None,
        help="the simulated camera's true mount = nominal * this (m, rad)",
    )
    p.add_argument("--json", action="store_true")
    _add_realism(p)
    p.set_defaults(handler=_demo)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "handler", None):
        parser.print_help()
        return 0
    try:
        return args.handler(args)
    except (FileNotFoundError, ValueError) as err:
        print(f"fruitpack {args.command}: {err}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
