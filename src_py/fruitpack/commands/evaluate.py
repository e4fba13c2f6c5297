"""`fruitpack` subcommands: held-out evaluations of the parts: segmentation, grasps, next-best-view, tracking."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from fruitpack import paths
from fruitpack.commands.common import add_realism
from fruitpack.grasping.registry import GENERATORS
from fruitpack.nbv.gain import METHODS, NORMALISATIONS
from fruitpack.nbv.policy import POLICIES
from fruitpack.workcell import FRUIT_KINDS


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
    elif args.generator == "all":
        rates = ", ".join(f"{g} {r['success_rate']:.0%}" for g, r in result["generators"].items())
        paired = ", ".join(
            f"{k.removesuffix('_success')} {v:+.1%} [{result['paired'][k + '_ci95'][0]:+.1%}, "
            f"{result['paired'][k + '_ci95'][1]:+.1%}]"
            for k, v in result["paired"].items()
            if not k.endswith("_ci95")
        )
        print(f"{result['scenes']} {result['fruit']} scenes: success {rates}; paired {paired}")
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

    gains = list(METHODS) if args.gain == "all" else [args.gain] if args.gain else None
    overrides = {
        k: v
        for k, v in (
            ("method", args.gain if args.gain not in (None, "all") else None),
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
            policies=POLICIES if args.policy == "all" else (args.policy,),
            gains=gains,
            oracle=args.oracle,
        )
    except (FileNotFoundError, ValueError, RuntimeError) as err:
        print(f"eval-nbv: {err}", file=sys.stderr)
        return 1
    if args.json:
        print(json.dumps(result))
        return 0
    print(f"{result['scenes']} {result['fruit']} scenes, top-view coverage {result['coverage_before']:.3f}:")
    for name, p in result["policies"].items():
        grasp = "" if p["grasp_success"] is None else f", grasp success {p['grasp_success']:.0%} of {p['trials']}"
        print(f"  {name:22s} coverage {p['coverage_gain']:+.3f}{grasp}, {p['latency_ms']:.1f} ms")
    for key, value in result["paired"].items():
        if not key.endswith("_ci95") and key != "scenes":
            ci = result["paired"][f"{key}_ci95"]
            print(f"  {key}: {value:+.3f} [{ci[0]:+.3f}, {ci[1]:+.3f}]")
    print(f"  (report in {args.out})")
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


def _eval_grading(args: argparse.Namespace) -> int:
    from fruitpack.evaluation.grading import evaluate

    try:
        result = evaluate(args.fruit, args.fruit_count, args.seed, args.out, realism=args.realism, model=args.model)
    except (FileNotFoundError, ValueError, RuntimeError) as err:
        print(f"eval-grading: {err}", file=sys.stderr)
        return 1
    if args.json:
        print(json.dumps(result))
    else:

        def rate(key):
            v, ci = result[key], result[key + "_ci95"]
            return "-" if v is None else f"{v:.1%} [{ci[0]:.1%}, {ci[1]:.1%}]"

        print(
            f"{result['graded_fruit']} {result['fruit']} graded ({result['rejects']} rejects in truth): reject "
            f"recall {rate('reject_recall')}, precision {rate('reject_precision')}; skin seen "
            f"{result['coverage_median']:.0%} (median); {result['inspection_s_per_fruit'] * 1000:.0f} ms a fruit"
        )
    return 0


def register(sub) -> None:
    p = sub.add_parser("eval-segmentation", help="the segmentation model on held-out generated images")
    p.add_argument("--images", type=int, default=200)
    p.add_argument("--seed", type=int, default=0, help="first scene seed (below 1,000,000: never in training)")
    p.add_argument("--backend", default="onnx", choices=["onnx", "ultralytics"])
    p.add_argument("--model", type=Path, default=None, help="model file (default: the shipped one)")
    p.add_argument("--out", type=Path, default=paths.RESULTS_DIR / "eval_segmentation")
    p.add_argument("--json", action="store_true")
    add_realism(p)
    p.set_defaults(handler=_eval_segmentation)
    p = sub.add_parser("eval-grading", help="the inspection and defect detector against the sim's grade of each fruit")
    p.add_argument("--fruit", default="apple", choices=["apple"])
    p.add_argument("--fruit-count", type=int, default=500)
    p.add_argument("--seed", type=int, default=0, help="first scene seed (below 1,000,000)")
    p.add_argument("--model", type=Path, default=paths.MODELS_DIR / "defect_net.onnx")
    p.add_argument("--out", type=Path, default=paths.RESULTS_DIR / "eval_grading")
    p.add_argument("--json", action="store_true")
    add_realism(p, "field")
    p.set_defaults(handler=_eval_grading)
    p = sub.add_parser("eval-grasps", help="grasp generators on fresh scenes, executed with a free-floating hand")
    p.add_argument("--fruit", default="apple", choices=FRUIT_KINDS)
    p.add_argument("--scenes", type=int, default=100)
    p.add_argument("--seed", type=int, default=0, help="first scene seed (below 1,000,000)")
    p.add_argument(
        "--generator",
        default="network",
        choices=sorted(GENERATORS) + ["all"],
        help="all: every generator on the same scenes, with their paired difference",
    )
    p.add_argument(
        "--perception",
        default="model",
        choices=["model", "truth"],
        help="segmentation by the shipped model, or the sim's true masks (isolates grasping)",
    )
    p.add_argument("--out", type=Path, default=paths.RESULTS_DIR / "eval_grasps")
    p.add_argument("--json", action="store_true")
    add_realism(p)
    p.set_defaults(handler=_eval_grasps)
    p = sub.add_parser("eval-nbv", help="one next-best-view step on scenes whose top view occludes the target partly")
    p.add_argument("--fruit", default="apple", choices=FRUIT_KINDS)
    p.add_argument("--scenes", type=int, default=30)
    p.add_argument("--seed", type=int, default=0, help="first scene seed (below 1,000,000)")
    p.add_argument(
        "--gain",
        choices=[*METHODS, "all"],
        help="the gain of policy gain (default: fruitpack.yaml's nbv.gain); all: every gain, each as its own policy",
    )
    p.add_argument("--policy", choices=[*POLICIES, "all"], default="all", help="the view policies compared")
    p.add_argument(
        "--oracle", action="store_true", help="also the candidate that adds the most coverage (renders every one)"
    )
    p.add_argument(
        "--normalisation",
        choices=list(NORMALISATIONS),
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
    add_realism(p)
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
