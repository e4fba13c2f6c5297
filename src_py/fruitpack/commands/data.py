"""`fruitpack` subcommands: data and models: a scene snapshot, the training data, training."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from fruitpack import paths
from fruitpack.commands.common import add_realism
from fruitpack.datasets import DEFECT_SEED_START, GRASP_SEED_START
from fruitpack.grasping.registry import GENERATORS
from fruitpack.workcell import FRUIT_KINDS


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


def _detect_grasps(args: argparse.Namespace) -> int:
    import numpy as np
    import yaml

    from fruitpack.grasping.offline import detect, read_frames, write_outputs

    try:
        if args.bag is not None:
            try:
                from fruitpack_ros.bag_frames import read_bag_frames
            except ImportError as err:
                raise ValueError(f"reading a bag needs ROS ({err}): source env.sh after make setup") from None
            frames = read_bag_frames(args.bag, args.frame)
        else:
            if args.color is None or args.depth is None or args.camera_info is None:
                raise ValueError("give --color, --depth and --camera-info, or --bag")
            if args.camera_pose is not None:
                data = yaml.safe_load(args.camera_pose.read_text())
                pose = np.asarray(data["T_world_optical"] if isinstance(data, dict) else data, float)
            else:  # the frames were taken from the first view of the loop
                from fruitpack.config import load_config
                from fruitpack.workcell import view_pose

                pose = view_pose(load_config()["perception"]["initial_view"])
            frames = read_frames(args.color, args.depth, args.camera_info, pose)
        result = write_outputs(args.out, detect(frames, args.generator))
    except (ValueError, KeyError, OSError) as err:
        print(f"detect-grasps: {err}", file=sys.stderr)
        return 1
    if args.json:
        print(json.dumps(result))
    else:
        print(
            f"{len(result['grasps'])} grasps on target {result['target_id']} in {result['latency_ms']:.0f} ms "
            f"({result['message']}); {args.out / 'grasps.json'}"
        )
    return 0 if result["success"] else 2


def _gen_yolo_data(args: argparse.Namespace) -> int:
    from fruitpack.datasets.yolo import generate

    summary = generate(args.images, args.seed, args.out, realism=args.realism, heaps=not args.no_heaps)
    print(
        json.dumps(summary)
        if args.json
        else f"wrote {summary['images']} images, {summary['instances']} instances to {args.out}"
    )
    return 0


def _gen_grasp_data(args: argparse.Namespace) -> int:
    from fruitpack.datasets.grasps import generate

    summary = generate(
        args.scenes,
        args.seed,
        args.out,
        workers=args.jobs,
        budget_s=args.minutes * 60,
        realism=args.realism,
        reach=not args.no_reach,
        resume=not args.fresh,
    )
    print(
        json.dumps(summary)
        if args.json
        else f"wrote {summary['samples']} samples from {summary['scenes']} "
        f"scenes to {args.out}; label precision {summary['label_precision']} over {summary['trials']} trials"
    )
    return 0


def _train(name: str, train, args: argparse.Namespace, shipped: str) -> int:
    """A train-* command: run it, one line on a failure, the shipped file and summary else."""
    try:
        result = train(args)
    except (RuntimeError, ValueError, FileNotFoundError) as err:
        print(f"{name}: {err}", file=sys.stderr)
        return 1
    print(json.dumps(result) if args.json else f"shipped {result[shipped]}: {result['summary']}")
    return 0


def _train_grasp(args: argparse.Namespace) -> int:
    from fruitpack.training.grasp import train_grasp

    return _train("train-grasp", train_grasp, args, "weights")


def _train_defects(args: argparse.Namespace) -> int:
    from fruitpack.training.defects import train_defects

    return _train("train-defects", train_defects, args, "model")


def _train_yolo(args: argparse.Namespace) -> int:
    from fruitpack.training.yolo import train, write_card

    if args.card_only:
        result = write_card(args.models_dir)
        print(json.dumps(result) if args.json else f"rewrote the model card in {args.models_dir}")
        return 0
    record = train(
        args.images,
        args.seed,
        args.imgsz,
        args.hours,
        args.epochs,
        args.batch,
        args.jobs,
        args.work,
        args.models_dir,
        args.realism,
    )
    print(
        json.dumps(record)
        if args.json
        else f"trained {record['model']} at {record['imgsz']} px: "
        f"val mask mAP50 {record['val']['val_mask_map50']:.3f}, shipped in {args.models_dir}"
    )
    return 0


def register(sub) -> None:
    p = sub.add_parser("sim-snapshot", help="build and settle a scene, render the top view, write it out")
    p.add_argument("--fruit", default="apple", choices=FRUIT_KINDS)
    p.add_argument("--count", type=int, default=15)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", type=Path, required=True, help="output folder")
    p.add_argument("--ideal-depth", action="store_true", help="render depth without the sensor model")
    p.add_argument("--json", action="store_true")
    p.set_defaults(handler=_sim_snapshot)
    p = sub.add_parser(
        "detect-grasps",
        help="grasps from recorded frames alone (colour, 16-bit depth in mm, camera_info), no sim or robot",
    )
    p.add_argument("--color", type=Path, default=None, help="colour image (PNG)")
    p.add_argument("--depth", type=Path, default=None, help="depth aligned to the colour, 16-bit PNG in mm")
    p.add_argument("--camera-info", dest="camera_info", type=Path, default=None, help="camera_info YAML")
    p.add_argument("--bag", type=Path, default=None, help="instead of the files: a bag record:=true wrote")
    p.add_argument("--frame", type=int, default=-1, help="with --bag: which complete frame of it (-1: the last)")
    p.add_argument(
        "--camera-pose",
        dest="camera_pose",
        type=Path,
        default=None,
        help="YAML with T_world_optical (4x4): the camera's pose (default: the pipeline's initial view)",
    )
    p.add_argument("--generator", choices=sorted(GENERATORS), default=None, help="default: fruitpack.yaml's")
    p.add_argument("--out", type=Path, required=True, help="folder for grasps.json and grasps.png")
    p.add_argument("--json", action="store_true")
    p.set_defaults(handler=_detect_grasps)
    p = sub.add_parser("gen-yolo-data", help="segmentation training images from the simulation (YOLO-seg labels)")
    p.add_argument("--images", type=int, required=True)
    p.add_argument("--seed", type=int, default=1_000_000, help="first scene seed (training seeds start at 1,000,000)")
    p.add_argument("--out", type=Path, required=True)
    add_realism(p, "field")
    p.add_argument("--no-heaps", action="store_true", help="no banana heaps (every banana scene dropped anywhere)")
    p.add_argument("--json", action="store_true")
    p.set_defaults(handler=_gen_yolo_data)
    p = sub.add_parser("gen-grasp-data", help="grasp network training data: labelled partial clouds of crate scenes")
    p.add_argument("--scenes", type=int, required=True)
    p.add_argument("--seed", type=int, default=GRASP_SEED_START, help="first scene seed (from 1,200,000)")
    p.add_argument("--out", type=Path, required=True)
    p.add_argument("--jobs", type=int, default=2, help="worker processes")
    p.add_argument(
        "--minutes", type=float, default=60.0, help="wall-time budget: no block starts after it (resume for the rest)"
    )
    add_realism(p, "field")
    p.add_argument("--no-reach", action="store_true", help="do not check the arm's reach of positive labels")
    p.add_argument("--fresh", action="store_true", help="empty --out first (default: keep finished blocks, resume)")
    p.add_argument("--json", action="store_true")
    p.set_defaults(handler=_gen_grasp_data)
    p = sub.add_parser("train-grasp", help="generate grasp data, train the grasp network on CPU, ship it to models/")
    # ten times the first model's 6648 regions: 2800 scenes of 24 regions (4 views, 2 fused)
    p.add_argument("--scenes", type=int, default=2800)
    p.add_argument("--seed", type=int, default=GRASP_SEED_START)
    p.add_argument(
        "--data-minutes", type=float, default=480.0, help="data budget; a rerun resumes the blocks not yet written"
    )
    p.add_argument("--train-minutes", type=float, default=120.0)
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
    p.add_argument(
        "--export-only",
        action="store_true",
        help="only export models/grasp_net.pt to models/grasp_net.onnx (what the generator runs)",
    )
    p.add_argument("--json", action="store_true")
    p.set_defaults(handler=_train_grasp)
    p = sub.add_parser(
        "train-defects", help="generate inspection crops, train the defect detector on CPU, ship it to models/"
    )
    p.add_argument("--scenes", type=int, default=200, help="scenes of 15 apples (the last shard of 10 is held out)")
    p.add_argument("--seed", type=int, default=DEFECT_SEED_START, help="first scene seed (from 1,600,000)")
    p.add_argument("--boost", type=float, default=8.0, help="defect shares times this in the training scenes")
    p.add_argument("--minutes", type=float, default=25.0, help="training wall-time budget")
    p.add_argument("--work", type=Path, default=paths.REPO_ROOT / "build" / "train-defects")
    p.add_argument("--models-dir", type=Path, default=paths.MODELS_DIR)
    p.add_argument("--json", action="store_true")
    p.set_defaults(handler=_train_defects)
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
    add_realism(p, "field")
    p.add_argument("--card-only", action="store_true", help="only re-evaluate the shipped model and rewrite its card")
    p.add_argument("--json", action="store_true")
    p.set_defaults(handler=_train_yolo)
