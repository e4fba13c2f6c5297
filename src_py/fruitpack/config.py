"""fruitpack's method parameters: fruitpack_description/config/fruitpack.yaml, the one file the
launch files, the dynamic_reconfigure defaults and the Python package all read."""

from __future__ import annotations

from functools import cache

import yaml

from fruitpack import paths

CONFIG_PATH = paths.CATKIN_SRC / "fruitpack_description" / "config" / "fruitpack.yaml"


@cache
def load_config() -> dict:
    with open(paths.require(CONFIG_PATH)) as f:
        return yaml.safe_load(f)


def grip_for(kind: str, config: dict | None = None):
    """(force N, closing speed m/s) of the grasp on a fruit kind, from grasping.grip (of
    `config`, a fruitpack.yaml mapping; default the file's)."""
    grip = (config or load_config())["grasping"]["grip"]
    if kind not in grip:
        raise ValueError(f"no grip for fruit kind '{kind}' in fruitpack.yaml (grasping.grip: {', '.join(grip)})")
    return float(grip[kind]["force"]), float(grip[kind]["speed"])
