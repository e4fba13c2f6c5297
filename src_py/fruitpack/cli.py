"""The `fruitpack` command line: one entry point, one subcommand per task.

Subcommands that measure something take ``--json`` and then print one JSON object as the
last line of standard output (SPEC "Machine-readable output"); progress goes to stderr. Each
group's parsers and handlers live in fruitpack.commands.
"""

from __future__ import annotations

import argparse
import importlib
import sys

from fruitpack import __version__
from fruitpack.commands import GROUPS

# One example per subcommand, shown under its help.
EXAMPLES = {
    "demo": "fruitpack demo --fruit apple --count 15 --seed 7 --realism field",
    "experiment": "fruitpack experiment --fruit apple --scenes 8 --count 15 --seed 0 --out results/x",
    "compare-tables": "fruitpack compare-tables results/table_quick_before_after/e546020 results/table_quick_before_after/HEAD",
    "eval-segmentation": "fruitpack eval-segmentation --images 200 --seed 0 --json",
    "eval-grasps": "fruitpack eval-grasps --fruit apple --scenes 100 --seed 0 --generator network --json",
    "eval-nbv": "fruitpack eval-nbv --fruit apple --scenes 30 --seed 0 --json",
    "eval-tracking": "fruitpack eval-tracking --grasps 100 --seed 0",
    "eval-grading": "fruitpack eval-grading --fruit apple --fruit-count 500 --seed 100000 --json",
    "calibrate-handeye": "fruitpack calibrate-handeye --sim --samples 15 --json",
    "sim-snapshot": "fruitpack sim-snapshot --fruit apple --count 15 --seed 3 --out results/snap --json",
    "gen-yolo-data": "fruitpack gen-yolo-data --images 2000 --seed 1000000 --out build/yolo",
    "gen-grasp-data": "fruitpack gen-grasp-data --scenes 560 --out build/grasp-data",
    "report": "fruitpack report results/loop --fruit-present 15",
    "shift": "fruitpack shift --trays 5 --seed 100000 --out results/shift",
    "print-targets": "fruitpack print-targets --out results/targets",
    "measure-workcell": "fruitpack measure-workcell --tray --touch 4 --write",
    "detect-grasps": "fruitpack detect-grasps --color snap/colour.png --depth snap/depth.png "
    "--camera-info snap/camera_info.yaml --camera-pose snap/camera_pose.yaml --out snap/grasps",
    "train-grasp": "fruitpack train-grasp",
    "train-yolo": "fruitpack train-yolo",
    "train-defects": "fruitpack train-defects",
    "gen-urdf": "fruitpack gen-urdf --check",
    "info": "fruitpack info --json",
    "bench": "fruitpack bench ilqr_dispose --json",
    "check-hw-launch": "fruitpack check-hw-launch --controller guarded",
}


class _Parser(argparse.ArgumentParser):
    """An option given without a help text still shows its default; a bad command line is one
    line on stderr (what was wrong and where the help is) and exit status 2."""

    def error(self, message):
        self.exit(2, f"{self.prog}: {message} (see {self.prog} --help)\n")

    def add_argument(self, *args, **kwargs):
        flag = kwargs.get("action") in ("store_true", "store_false", "help", "version")
        if "help" not in kwargs and not flag and not kwargs.get("required") and kwargs.get("default") is not None:
            kwargs["help"] = "(default: %(default)s)"
        return super().add_argument(*args, **kwargs)


class _Subcommands:
    """add_subparsers' action, each parser made with its defaults in the help and its example."""

    def __init__(self, action):
        self.action = action

    def add_parser(self, name, **kwargs):
        kwargs.setdefault("formatter_class", argparse.ArgumentDefaultsHelpFormatter)
        if name in EXAMPLES:
            kwargs.setdefault("epilog", f"example: {EXAMPLES[name]}")
        return self.action.add_parser(name, **kwargs)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="fruitpack", description=__doc__.splitlines()[0])
    parser.add_argument("--version", action="version", version=f"fruitpack {__version__}")
    sub = _Subcommands(parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser))
    for group in GROUPS:
        importlib.import_module(f"fruitpack.commands.{group}").register(sub)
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
