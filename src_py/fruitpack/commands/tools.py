"""`fruitpack` subcommands: the repository's tools: the URDF, versions, the benchmarks, the hardware launch check."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from fruitpack import __version__, paths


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


def register(sub) -> None:
    p = sub.add_parser("gen-urdf", help="generate the Panda URDF from the description YAMLs")
    p.add_argument("--out", type=Path, default=None, help="output file (default: the description package's)")
    p.add_argument("--check", action="store_true", help="only check that the file is up to date")
    p.set_defaults(handler=_gen_urdf)
    p = sub.add_parser("info", help="versions, paths and the robot's joints")
    p.add_argument("--json", action="store_true")
    p.set_defaults(handler=_info)
    p = sub.add_parser("bench", help="run the benchmarks (all, or those named)")
    p.add_argument("names", nargs="*", help="benchmark names (default: all)")
    p.add_argument("--json", action="store_true")
    p.set_defaults(handler=_bench)
    p = sub.add_parser(
        "check-hw-launch", help="the packages hw.launch needs that this machine lacks, then roslaunch's own check of it"
    )
    p.add_argument("--controller", default="guarded", choices=["guarded", "plain"])
    p.add_argument("--robot-ip", default="172.16.0.2", help="only to fill the launch's required argument")
    p.add_argument("--json", action="store_true")
    p.set_defaults(handler=_check_hw_launch)
