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


def _corner(text: str) -> tuple[float, float]:
    try:
        x, y = (float(v) for v in text.split(","))
    except ValueError as err:
        raise argparse.ArgumentTypeError(f"a corner is x,y in metres (got '{text}')") from err
    return x, y


def _measure_workcell(args: argparse.Namespace) -> int:
    """The crate (touched or given corners) and the tray (its cells through the grid detector),
    fitted, checked, printed, and written into the workcell YAML with --write."""
    import numpy as np
    import yaml

    from fruitpack.calibration import workcell_measure as wm

    yaml_path = args.yaml
    try:
        cfg = yaml.safe_load(paths.require(yaml_path).read_text())
        result, crate_fit, tray_fit = {"yaml": str(yaml_path), "written": False}, None, None
        if args.crate_corners or args.touch:
            if args.touch:
                ros = _ros_calibration()
                say = lambda k: print(
                    f"corner {k + 1} of {args.touch} ({'-+'[wm.CRATE_CORNERS[k][0] > 0]}x "
                    f"{'-+'[wm.CRATE_CORNERS[k][1] > 0]}y): the closed fingertips on the crate's inner corner, "
                    "then Enter",
                    file=sys.stderr,
                    flush=True,
                )
                corners = [p[:2] for p in ros.tcp_positions_on_enter(args.touch, say, timeout=args.timeout)]
            else:
                corners = args.crate_corners
            crate_fit = wm.crate_from_corners(np.array(corners), cfg)
            result["crate"] = crate_fit.as_dict()
            limit = float(cfg["crate"]["placement_tolerance"]["yaw_deg"])
            if abs(np.degrees(crate_fit.yaw)) > limit:
                raise ValueError(
                    f"the crate stands {np.degrees(crate_fit.yaw):.2f} deg turned (the fixture allows {limit:g}): "
                    "re-seat it in its fixture; workcell.yaml keeps no crate yaw"
                )
        if args.tray:
            from fruitpack.config import load_config
            from fruitpack.workcell import view_pose

            ros = _ros_calibration()
            view = load_config()["loop"]["grid_view"]
            tray_fit = wm.tray_from_cells(ros.grid_cells_through_ros(view, view_pose(view), args.timeout), cfg)
            result["tray"] = tray_fit.as_dict()
        if crate_fit is None and tray_fit is None:
            raise ValueError("nothing to measure: --tray, --touch N or --crate-corners")
        if args.write:
            wm.write_poses(yaml_path, crate_fit, tray_fit)
            result["written"] = True
    except (ValueError, RuntimeError, TimeoutError, OSError) as err:
        print(f"measure-workcell: {err}", file=sys.stderr)
        return 1
    if args.json:
        print(json.dumps(result))
    else:
        for name in ("crate", "tray"):
            if name in result:
                r = result[name]
                print(
                    f"{name}: centre {r['center']}, yaw {r['yaw_deg']:+.2f} deg, {r['points']} points, "
                    f"worst {r['max_residual_mm']:.1f} mm from the fit"
                )
        print(f"wrote {yaml_path}" if result["written"] else "not written (--write)")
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
    p = sub.add_parser(
        "measure-workcell",
        help="the crate's and the tray's true poses (touched corners; the tray's cells) into workcell.yaml",
    )
    p.add_argument("--tray", action="store_true", help="ROS: the tray from its cells, seen from the grid view")
    p.add_argument(
        "--touch", type=int, choices=[3, 4], help="ROS: the crate from 3 or 4 inner corners touched with the TCP"
    )
    p.add_argument(
        "--crate-corners",
        type=_corner,
        nargs="+",
        metavar="X,Y",
        help="the crate from its inner corners measured otherwise, world metres, in the order -x-y +x-y +x+y -x+y",
    )
    p.add_argument("--yaml", type=Path, default=paths.DESCRIPTION_CONFIG / "workcell.yaml", help="the file to update")
    p.add_argument("--write", action="store_true", help="write the measured poses (else only print them)")
    p.add_argument("--timeout", type=float, default=60.0, help="ROS: seconds to wait for each step")
    p.add_argument("--json", action="store_true")
    p.set_defaults(handler=_measure_workcell)
