"""Which view comes next: view policies under one interface, as active_grasp has them.

- `top`: the initial view only (no next-best-view step; the baseline without active perception).
- `list`: the first candidate not yet visited, in the predefined order.
- `random`: a candidate not yet visited, uniformly (the policy's own generator).
- `gain` (thesis 3.5): the best gain at or above the minimum; without one, the predefined
  order; with no target detected, the next view in the list.
Every choice also names the view `list` would have taken, so a run can tell how often the
policy chose otherwise."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

POLICIES = ("top", "list", "random", "gain")


@dataclass(frozen=True)
class ViewChoice:
    index: int | None  # into the candidate list; None: no view (every one visited, or policy top)
    reason: str
    list_index: int | None = None  # the view the predefined order takes


def choose_view(
    names: Sequence[str],
    gains: Sequence[float] | None,
    min_gain: float,
    visited: Sequence[str] = (),
    policy: str = "gain",
    rng: np.random.Generator | None = None,
) -> ViewChoice:
    """names: the candidates in their predefined order; gains: one per candidate, or None when
    no target was detected (or the policy needs none); visited: views already looked from
    (never chosen again); rng: `random`'s generator."""
    if policy not in POLICIES:
        raise ValueError(f"policy must be one of {POLICIES}, not '{policy}'")
    seen = set(visited)
    open_ = [k for k, n in enumerate(names) if n not in seen]
    if not open_:
        return ViewChoice(None, "every candidate view has been visited")
    first = open_[0]
    if policy == "top":
        return ViewChoice(None, "policy top: the initial view only", first)
    if policy == "list":
        return ViewChoice(first, f"policy list: the next view in the list ({names[first]})", first)
    if policy == "random":
        if rng is None:
            raise ValueError("policy random needs a generator")
        k = open_[int(rng.integers(len(open_)))]
        return ViewChoice(k, f"policy random: {names[k]} of {len(open_)} open views", first)
    if gains is None:
        return ViewChoice(first, f"no target detected: the next view in the list ({names[first]})", first)
    g = np.asarray(gains, float)
    if len(g) != len(names):
        raise ValueError(f"{len(g)} gains for {len(names)} views")
    best = max(open_, key=lambda k: (g[k] if np.isfinite(g[k]) else -np.inf, -k))
    if np.isfinite(g[best]) and g[best] >= min_gain:
        return ViewChoice(best, f"best gain {g[best]:.3f} (>= {min_gain:g}) at {names[best]}", first)
    top = np.nanmax(np.where(np.isfinite(g[open_]), g[open_], np.nan)) if np.isfinite(g[open_]).any() else 0.0
    return ViewChoice(
        first, f"no gain reaches {min_gain:g} (best {top:.3f}): the predefined order ({names[first]})", first
    )
