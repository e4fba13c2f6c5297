"""Which view comes next (thesis 3.5): the best gain at or above the minimum; without one, the
views in their predefined order; with no target detected, simply the next view in the list."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class ViewChoice:
    index: int | None  # into the candidate list; None when every view has been visited
    reason: str


def choose_view(
    names: Sequence[str], gains: Sequence[float] | None, min_gain: float, visited: Sequence[str] = ()
) -> ViewChoice:
    """names: the candidates in their predefined order; gains: one per candidate, or None when
    no target was detected; visited: views already looked from (never chosen again)."""
    open_ = [k for k, n in enumerate(names) if n not in set(visited)]
    if not open_:
        return ViewChoice(None, "every candidate view has been visited")
    if gains is None:
        return ViewChoice(open_[0], f"no target detected: the next view in the list ({names[open_[0]]})")
    g = np.asarray(gains, float)
    if len(g) != len(names):
        raise ValueError(f"{len(g)} gains for {len(names)} views")
    best = max(open_, key=lambda k: (g[k] if np.isfinite(g[k]) else -np.inf, -k))
    if np.isfinite(g[best]) and g[best] >= min_gain:
        return ViewChoice(best, f"best gain {g[best]:.3f} (>= {min_gain:g}) at {names[best]}")
    return ViewChoice(
        open_[0],
        f"no gain reaches {min_gain:g} (best {np.nanmax(g[open_]) if len(open_) else 0:.3f}): "
        f"the predefined order ({names[open_[0]]})",
    )
