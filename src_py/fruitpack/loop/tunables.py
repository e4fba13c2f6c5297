"""The operator's tunables of a running loop (fruitpack_bringup's Loop.cfg, through
dynamic_reconfigure): read from LoopSettings and applied onto a copy, each checked; the loop
takes new settings between cycles (PickingLoop.retune). ROS-free."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import replace

from fruitpack.loop.settings import LoopSettings

# name: (where it lives, what it must be). "rules." fields are LoopRules'.
TUNABLES = {
    "velocity_scaling": ("velocity_scaling", "in (0, 1]"),
    "grip_force": ("grip_force", "N, in (0, the gripper's force limit]"),
    "grip_speed": ("grip_speed", "m/s, in (0, the fingers' speed limit]"),
    "min_grasp_score": ("rules.min_grasp_score", "in [0, 1]"),
    "max_approach_error": ("max_approach_error", "m, > 0"),
    "release_gap": ("release_gap", "m, >= 0"),
    "stop_force": ("stop_force", "N, >= 0 (0: unguarded)"),
}


def tunables(settings: LoopSettings) -> dict[str, float]:
    """The tunables' values in `settings`."""
    out = {}
    for name, (path, _) in TUNABLES.items():
        owner = settings.rules if path.startswith("rules.") else settings
        out[name] = float(getattr(owner, path.removeprefix("rules.")))
    return out


def retuned(
    settings: LoopSettings, values: Mapping[str, float], force_limit: float, speed_limit: float
) -> LoopSettings:
    """A copy of `settings` with `values` (tunable names); ValueError naming every value out of
    its range (nothing applied then). force_limit, speed_limit: the gripper's (N, m/s)."""
    unknown = set(values) - set(TUNABLES)
    if unknown:
        raise ValueError(f"not a loop tunable: {', '.join(sorted(unknown))} (tunables: {', '.join(TUNABLES)})")
    v = {k: float(x) for k, x in values.items()}
    ok = {
        "velocity_scaling": lambda x: 0.0 < x <= 1.0,
        "grip_force": lambda x: 0.0 < x <= force_limit,
        "grip_speed": lambda x: 0.0 < x <= speed_limit,
        "min_grasp_score": lambda x: 0.0 <= x <= 1.0,
        "max_approach_error": lambda x: x > 0.0,
        "release_gap": lambda x: x >= 0.0,
        "stop_force": lambda x: x >= 0.0,
    }
    bad = [f"{k} {x:g} ({TUNABLES[k][1]})" for k, x in v.items() if not (math.isfinite(x) and ok[k](x))]
    if bad:
        raise ValueError("out of range: " + "; ".join(bad))
    rules = {path[len("rules.") :]: v[k] for k, (path, _) in TUNABLES.items() if k in v and path.startswith("rules.")}
    own = {path: v[k] for k, (path, _) in TUNABLES.items() if k in v and not path.startswith("rules.")}
    return replace(settings, rules=replace(settings.rules, **rules), **own)


def changes(old: LoopSettings, new: LoopSettings) -> str:
    """'name old -> new, ...' of the tunables that differ ('' when none)."""
    a, b = tunables(old), tunables(new)
    return ", ".join(f"{k} {a[k]:g} -> {b[k]:g}" for k in TUNABLES if a[k] != b[k])
