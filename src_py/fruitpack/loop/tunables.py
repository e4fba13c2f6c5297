"""The operator's tunables of a running loop (fruitpack_bringup's Loop.cfg, through
dynamic_reconfigure): read from LoopSettings and applied onto a copy, each checked; the loop
takes new settings between cycles (PickingLoop.retune). ROS-free."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import replace

from fruitpack.loop.settings import LoopSettings

# name: (where it lives, what it must be, the rule). "rules." fields are LoopRules'; the rules
# take the gripper's force and speed limits (N, m/s).
TUNABLES = {
    "velocity_scaling": ("velocity_scaling", "in (0, 1]", lambda x, f, v: 0.0 < x <= 1.0),
    "grip_force": ("grip_force", "N, in (0, the gripper's force limit]", lambda x, f, v: 0.0 < x <= f),
    "grip_speed": ("grip_speed", "m/s, in (0, the fingers' speed limit]", lambda x, f, v: 0.0 < x <= v),
    "min_grasp_score": ("rules.min_grasp_score", "in [0, 1]", lambda x, f, v: 0.0 <= x <= 1.0),
    "max_approach_error": ("max_approach_error", "m, > 0", lambda x, f, v: x > 0.0),
    "release_gap": ("release_gap", "m, >= 0", lambda x, f, v: x >= 0.0),
    "stop_force": ("stop_force", "N, >= 0 (0: unguarded)", lambda x, f, v: x >= 0.0),
}
RULES = "rules."


def tunables(settings: LoopSettings) -> dict[str, float]:
    """The tunables' values in `settings`."""
    out = {}
    for name, (path, _, _) in TUNABLES.items():
        owner = settings.rules if path.startswith(RULES) else settings
        out[name] = float(getattr(owner, path.removeprefix(RULES)))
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
    bad = [
        f"{k} {x:g} ({TUNABLES[k][1]})"
        for k, x in v.items()
        if not (math.isfinite(x) and TUNABLES[k][2](x, force_limit, speed_limit))
    ]
    if bad:
        raise ValueError("out of range: " + "; ".join(bad))
    rules, own = {}, {}
    for k, x in v.items():
        path = TUNABLES[k][0]
        (rules if path.startswith(RULES) else own)[path.removeprefix(RULES)] = x
    return replace(settings, rules=replace(settings.rules, **rules), **own)


def changes(old: LoopSettings, new: LoopSettings) -> str:
    """'name old -> new, ...' of the tunables that differ ('' when none)."""
    a, b = tunables(old), tunables(new)
    return ", ".join(f"{k} {a[k]:g} -> {b[k]:g}" for k in TUNABLES if a[k] != b[k])
