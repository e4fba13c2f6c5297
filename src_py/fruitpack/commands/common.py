"""What several subcommands share."""

from __future__ import annotations

import argparse


def add_realism(p: argparse.ArgumentParser) -> None:
    from fruitpack.sim.realism import REALISMS

    p.add_argument(
        "--realism",
        default="nominal",
        choices=REALISMS,
        help="the simulated cell: nominal (its description files) or field (true poses, sensors and "
        "fruit drawn per scene, fruitpack_sim/config/realism.yaml)",
    )
