"""Which of the picking loop's dependencies answer now.

A `Dependency` is a name and a probe that returns None while the dependency is up and the
reason while it is not (a service that does not accept a connection, a topic whose publishers
are all gone). `DependencyMonitor.require()` raises `DependencyDown` naming every dependency
that is down, so the loop waits (with backoff, see `PickingLoop._step`) instead of commanding
the robot on a pipeline with a hole in it. ROS-free: the ROS probes are built by the node
(`fruitpack_bringup/scripts/picking_loop`)."""

from __future__ import annotations

from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass

from fruitpack.loop.errors import DependencyDown


@dataclass
class Dependency:
    name: str
    probe: Callable[[], str | None]  # None: up; otherwise why it is not


class DependencyMonitor:
    def __init__(self, dependencies: Sequence[Dependency]):
        self.dependencies = list(dependencies)

    def down(self, names: Iterable[str] | None = None) -> list[tuple[str, str]]:
        """(name, reason) of every dependency (of `names`, if given) that is down now; a probe
        that raises counts as down with its error."""
        wanted = None if names is None else set(names)
        out = []
        for d in self.dependencies:
            if wanted is not None and d.name not in wanted:
                continue
            try:
                why = d.probe()
            except Exception as err:  # a probe must never take the loop down with it
                why = f"probe failed: {err}"
            if why:
                out.append((d.name, why))
        return out

    def require(self, names: Iterable[str] | None = None) -> None:
        down = self.down(names)
        if down:
            raise DependencyDown("; ".join(f"{name} is down ({why})" for name, why in down))
