"""What several subcommands share."""

from __future__ import annotations

import argparse


def add_realism(p: argparse.ArgumentParser, default: str = "nominal") -> None:
    """--realism; training data defaults to field (what the pipeline will see)."""
    from fruitpack.sim.realism import REALISMS

    p.add_argument(
        "--realism",
        default=default,
        choices=REALISMS,
        help="the simulated cell: nominal (its description files) or field (true poses, sensors and "
        "fruit drawn per scene, fruitpack_sim/config/realism.yaml)",
    )


def add_mount_offset(p: argparse.ArgumentParser, help_text: str) -> None:
    """--mount-offset X Y Z ROLL PITCH YAW: the simulated camera's true mount off the nominal."""
    p.add_argument(
        "--mount-offset",
        type=float,
        nargs=6,
        metavar=("X", "Y", "Z", "ROLL", "PITCH", "YAW"),
        default=None,
        help=help_text,
    )
