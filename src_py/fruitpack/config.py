"""fruitpack's method parameters: fruitpack_bringup/config/fruitpack.yaml, the one file the
launch files, the dynamic_reconfigure defaults and the Python package all read."""

from __future__ import annotations

from functools import lru_cache

import yaml

from fruitpack import paths

CONFIG_PATH = paths.CATKIN_SRC / "fruitpack_bringup" / "config" / "fruitpack.yaml"


@lru_cache(maxsize=None)
def load_config() -> dict:
    with open(paths.require(CONFIG_PATH)) as f:
        return yaml.safe_load(f)
