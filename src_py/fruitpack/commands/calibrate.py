"""`fruitpack` subcommands: hand-eye calibration, in the simulation or through the hand_eye_calibrator node."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from fruitpack import paths
from fruitpack.commands.common import add_mount_offset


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
        if "translation_error_mm" in result:
            line += (
                f"; against the sim's true mount {result['translation_error_mm']:.2f} mm {result['rotation_error_deg']:.3f} deg "
                f"(nominal was {result['nominal_translation_error_mm']:.2f} mm {result['nominal_rotation_error_deg']:.3f} deg)"
            )
        print(line + f"; wrote {result['yaml']}")
    return 0


def _print_targets(args: argparse.Namespace) -> int:
    from fruitpack.calibration.targets import print_targets

    try:
        result = print_targets(args.out, args.dpi)
    except (ValueError, OSError) as err:
        print(f"print-targets: {err}", file=sys.stderr)
        return 1
    if args.json:
        print(json.dumps(result))
    else:
        for name, t in result["targets"].items():
            print(f"{name}: {t['pdf']} ({t['width_mm']:.0f} x {t['height_mm']:.0f} mm; {t['place']})")
        print(f"print the PDFs at 100 % (no fit to page); check the sizes with a ruler; {args.out / 'targets.json'}")
    return 0


def register(sub) -> None:
    p = sub.add_parser(
        "calibrate-handeye",
        help="hand-eye calibration from board views (in the sim, or through a running calibration node)",
    )
    p.add_argument("--sim", action="store_true", help="in-process simulation (no ROS) with a perturbed true mount")
    p.add_argument("--seed", type=int, default=0, help="--sim: the sample poses' (and a random mount offset's) seed")
    p.add_argument("--samples", type=int, default=15)
    p.add_argument("--method", default="tsai", choices=["tsai", "park", "horaud", "andreff", "daniilidis"])
    add_mount_offset(p, "--sim: true mount = nominal * this (m, rad); default random, a few mm and deg")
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
        "print-targets", help="the calibration board and the tray markers at true scale (PDF, PNG), from workcell.yaml"
    )
    p.add_argument("--out", type=Path, required=True, help="folder for the PDFs, PNGs and targets.json")
    p.add_argument("--dpi", type=int, default=300)
    p.add_argument("--json", action="store_true")
    p.set_defaults(handler=_print_targets)
