"""The fault scenarios' harness: one sim.launch episode (fruitpack.experiments.episode.run_episode)
with tests/faults/injector.py beside it on the same master, and what both recorded."""

import json
import os
import subprocess
import sys
from pathlib import Path

from fruitpack.experiments.episode import _free_port, read_jsonl, run_episode

INJECTOR = Path(__file__).with_name("injector.py")
EPISODE_LIMIT_S = 900.0
# A goal sent just before a fault began can be seen this much later, and the loop's own probe
# can find a node back this much before the injector's does.
MARGIN_S = 0.3


class Run:
    def __init__(
        self, plan, out: Path, count: int, seed: int, layout: str = "random", extra_args=(), injector_env=None
    ):
        self.out = out
        out.mkdir(parents=True, exist_ok=True)
        port = _free_port()
        report = out / "report.json"
        env = dict(os.environ, ROS_MASTER_URI=f"http://127.0.0.1:{port}", **(injector_env or {}))
        with open(out / "injector.log", "w") as log:
            inj = subprocess.Popen(
                [sys.executable, str(INJECTOR), plan, str(report)], env=env, stdout=log, stderr=subprocess.STDOUT
            )
            try:
                self.summary = run_episode(
                    "apple",
                    count,
                    seed,
                    out,
                    timeout_s=EPISODE_LIMIT_S,
                    port=port,
                    layout=layout,
                    extra_args=extra_args,
                )
            finally:
                try:
                    inj.wait(timeout=20)
                except subprocess.TimeoutExpired:
                    inj.kill()
        self.report = (
            json.loads(report.read_text())
            if report.exists()
            else {"errors": ["no report"], "faults": [], "states": [], "goals": []}
        )
        self.attempts = read_jsonl(out / "attempts.jsonl")
        self.count = count

    def fault(self, name):
        found = [f for f in self.report["faults"] if f["fault"] == name]
        assert found, f"{name} was never injected: {self.report['errors']}\n{self.tail()}"
        return found[0]

    def goals_during(self, fault):
        end = fault["end"] - MARGIN_S if fault["end"] is not None else float("inf")
        return [g for g in self.report["goals"] if fault["start"] + MARGIN_S < g[0] < end]

    def states_during(self, fault):
        end = fault["end"] if fault["end"] is not None else float("inf")
        return [line for t, line in self.report["states"] if fault["start"] <= t <= end + 1.0]

    def tail(self):
        log = self.out / "roslaunch.log"
        return log.read_text()[-3000:] if log.exists() else ""

    def check_accounting(self):
        """attempts.jsonl holds each attempt once, as the loop counted them, and every fruit
        is in a cell, in the crate, or recorded as dropped."""
        s = self.summary
        assert s["finished"], f"the loop did not finish: {s['stop_reason']}\n{self.tail()}"
        indices = [a["index"] for a in self.attempts]
        assert indices == list(range(len(indices))), indices
        truth = [t for t in read_jsonl(self.out / "truth.jsonl") if t.get("event") == "attempt"]
        assert len(truth) == len(self.attempts), (len(truth), len(self.attempts))
        dropped = sum(a["dropped"] for a in self.attempts)
        assert s["placed_in_cells"] + s["left_in_crate"] + s["dropped_outside"] == self.count, s
        assert s["dropped_outside"] <= dropped, (s, dropped)
