"""The cell's diagnostics aggregated, ROS-free: what every node's diagnostic_updater reports on
/diagnostics, grouped by node, rolled up to one status per node and one for the cell, with a
node that stops reporting turned STALE after `timeout` seconds (wall time: a dead node sends
nothing, and the sim's clock may stand still while it waits).

Debian 12's diagnostic_aggregator has no analyzer plugins its pluginlib can load, so the cell
brings this one (fruitpack_bringup's diagnostics_aggregator node publishes its report on
/diagnostics_agg, which `rosdiagnostic` and rqt_robot_monitor read). Levels are ROS's: OK 0,
WARN 1, ERROR 2, STALE 3; a group takes the highest of its members'."""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field

OK, WARN, ERROR, STALE = 0, 1, 2, 3
LEVEL_NAMES = {OK: "OK", WARN: "WARN", ERROR: "ERROR", STALE: "STALE"}
ROOT = "/fruitpack"


@dataclass
class Status:
    """One status as a node reported it (a diagnostic_msgs/DiagnosticStatus, ROS-free)."""

    name: str  # "node: check", as diagnostic_updater names its tasks
    level: int
    message: str
    hardware_id: str = ""
    values: dict[str, str] = field(default_factory=dict)

    @property
    def node(self) -> str:
        return self.name.split(":", 1)[0].strip().lstrip("/") or "unknown"

    @property
    def check(self) -> str:
        return self.name.split(":", 1)[1].strip() if ":" in self.name else self.name


@dataclass
class Report:
    """One line of the aggregated report: a path (/fruitpack, /fruitpack/<node>,
    /fruitpack/<node>/<check>), its level and message."""

    path: str
    level: int
    message: str
    hardware_id: str = ""
    values: dict[str, str] = field(default_factory=dict)


class Aggregator:
    """Statuses by node; `expected` nodes are reported (STALE) before they first report too."""

    def __init__(self, expected: Sequence[str] = (), timeout: float = 1.5):
        if not timeout > 0:
            raise ValueError("the stale timeout must be positive")
        self.timeout = float(timeout)
        self.expected = [n.lstrip("/") for n in expected]
        self._latest: dict[str, dict[str, Status]] = {}  # node -> check -> status
        self._received: dict[str, float] = {}  # node -> time of its last report

    def add(self, statuses: Iterable[Status], now: float) -> None:
        for s in statuses:
            self._latest.setdefault(s.node, {})[s.check] = s
            self._received[s.node] = now

    def report(self, now: float) -> list[Report]:
        """The cell first, then each node and its checks (nodes in name order)."""
        nodes = sorted(set(self.expected) | set(self._latest))
        lines, worst = [], OK
        for node in nodes:
            checks = self._latest.get(node, {})
            age = now - self._received[node] if node in self._received else None
            if age is None:
                level, message = STALE, "no report yet"
            elif age > self.timeout:
                level, message = STALE, f"no report for {age:.1f} s (the node may be down)"
            else:
                level = max((s.level for s in checks.values()), default=OK)
                bad = [f"{c}: {s.message}" for c, s in sorted(checks.items()) if s.level == level and level > OK]
                message = "; ".join(bad) if bad else "OK"
            node_line = Report(f"{ROOT}/{node}", level, message)
            child_level = (lambda s: STALE) if level == STALE else (lambda s: s.level)
            children = [
                Report(f"{ROOT}/{node}/{c}", child_level(s), s.message, s.hardware_id, dict(s.values))
                for c, s in sorted(checks.items())
            ]
            lines += [node_line, *children]
            worst = max(worst, level)
        down = [n for n in nodes if any(r.path == f"{ROOT}/{n}" and r.level >= ERROR for r in lines)]
        summary = "all nodes OK" if worst == OK else f"{LEVEL_NAMES[worst]}: " + (", ".join(down) or "warnings")
        return [Report(ROOT, worst, summary), *lines]
