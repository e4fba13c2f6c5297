"""`fruitpack experiment`: scenes run headless through the whole ROS pipeline (sim.launch, as the
demo), one episode per scene seed, with the protocol and ablations of an ExperimentSpec.

Layout of an experiment folder:
- spec.json: what was asked (a resume must ask the same);
- scene_NNN_seed_S/: one episode's files (fruitpack.experiments.episode), its summary.json says
  whether the loop finished;
- attempts.jsonl: every attempt of every scene (with `scene` and `seed`), appended and flushed as
  it happens, and rewritten from the finished scenes when a run starts or ends;
- summary.json: SPEC's metrics over the finished scenes, each scene's own, the wall time;
- report.md and report/*.png (fruitpack.experiments.report).

A resumed run keeps every finished scene as it was recorded and runs each other scene anew
from its seed (its folder is emptied first), so no attempt is counted twice or lost."""

from __future__ import annotations

import json
import os
import shutil
import signal
import sys
import threading
import time
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor, as_completed
from dataclasses import asdict, dataclass
from pathlib import Path

from tqdm import tqdm

from fruitpack.datasets import TRAINING_SEED_START
from fruitpack.experiments.episode import read_jsonl, run_episode
from fruitpack.loop.metrics import merge_damage, summarise, unattempted, with_damage, with_truth
from fruitpack.paths import code_version
from fruitpack.sim.realism import check_realism, provenance

PROTOCOLS = ("thesis", "vgn")
GRASPS = ("network", "geometric")
VGN_FAILURES_IN_A_ROW = 2
CODE_VERSION_FILE = "code_version.txt"


@dataclass(frozen=True)
class ExperimentSpec:
    fruit: str = "apple"
    scenes: int = 1
    count: int = 15
    seed: int = 0
    protocol: str = "thesis"
    grasp: str = "network"
    nbv: bool = True
    collision_check: bool = True
    modified_score: bool = True
    realism: str = "nominal"
    minutes_per_scene: float = 30.0

    def __post_init__(self):
        if self.protocol not in PROTOCOLS:
            raise ValueError(f"protocol must be one of {PROTOCOLS}, not '{self.protocol}'")
        if self.grasp not in GRASPS:
            raise ValueError(f"grasp must be one of {GRASPS}, not '{self.grasp}'")
        if self.scenes < 1 or self.count < 1:
            raise ValueError("scenes and count must be at least 1")
        check_realism(self.realism)
        if self.seed < 0 or self.seed + self.scenes > TRAINING_SEED_START:
            raise ValueError(f"scene seeds must lie in [0, {TRAINING_SEED_START}) (above are training data)")

    def seeds(self) -> list[int]:
        return list(range(self.seed, self.seed + self.scenes))

    def launch_args(self) -> list[str]:
        """sim.launch arguments of the protocol and the ablations."""
        on = lambda v: str(bool(v)).lower()  # noqa: E731
        args = [
            f"generator:={self.grasp}",
            f"nbv:={on(self.nbv)}",
            f"collision_check:={on(self.collision_check)}",
            f"modified_score:={on(self.modified_score)}",
        ]
        if self.protocol == "vgn":
            args.append(f"max_consecutive_failures:={VGN_FAILURES_IN_A_ROW}")
        return args

    def stored(self) -> dict:
        """What must match for a resume (the time limit may change)."""
        d = asdict(self)
        d.pop("minutes_per_scene")
        return d


EpisodeFn = Callable[..., dict]


def scene_dir(out: Path, k: int, seed: int) -> Path:
    return out / f"scene_{k:03d}_seed_{seed}"


def _read_code_version(path: Path) -> str | None:
    f = path / CODE_VERSION_FILE
    return f.read_text().strip() if f.exists() else None


def scene_finished(path: Path) -> bool:
    summary = path / "summary.json"
    if not summary.exists():
        return False
    try:
        return bool(json.loads(summary.read_text()).get("finished"))
    except ValueError:
        return False


def stop_leftover_launch(d: Path) -> None:
    """Ends the process group of the roslaunch an earlier run recorded in d (roslaunch.pid)."""
    pid_file = d / "roslaunch.pid"
    try:
        pgid = int(pid_file.read_text())
    except (OSError, ValueError):
        return
    for sig in (signal.SIGINT, signal.SIGKILL):
        try:
            os.killpg(pgid, sig)
        except (ProcessLookupError, PermissionError):
            return
        time.sleep(5.0 if sig == signal.SIGINT else 0.5)


class Experiment:
    def __init__(
        self,
        spec: ExperimentSpec,
        out: Path,
        episode: EpisodeFn = run_episode,
        on_attempt: Callable[[dict], None] | None = None,
        progress: bool = True,
    ):
        self.spec, self.out = spec, Path(out)
        self.episode, self.on_attempt, self.progress = episode, on_attempt, progress
        self.lock = threading.Lock()
        self.stop = threading.Event()

    @property
    def attempts_path(self) -> Path:
        return self.out / "attempts.jsonl"

    def scenes(self):
        return [(k, s, scene_dir(self.out, k, s)) for k, s in enumerate(self.spec.seeds())]

    def _check_spec(self, resume: bool) -> None:
        path = self.out / "spec.json"
        if path.exists():
            stored = json.loads(path.read_text())
            if not resume:
                raise RuntimeError(f"{self.out} holds an experiment already: --resume it or choose another --out")
            if stored != self.spec.stored():
                changed = sorted(
                    k for k in set(stored) | set(self.spec.stored()) if stored.get(k) != self.spec.stored().get(k)
                )
                raise RuntimeError(f"--resume with a different experiment ({', '.join(changed)} differ from {path})")
        self.out.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(self.spec.stored(), indent=1) + "\n")

    def _rewrite_attempts(self) -> None:
        """attempts.jsonl from the finished scenes, in scene order."""
        with self.lock, open(self.attempts_path, "w") as f:
            for k, seed, d in self.scenes():
                if scene_finished(d):
                    for a in read_jsonl(d / "attempts.jsonl"):
                        f.write(json.dumps({**a, "scene": k, "seed": seed}) + "\n")

    def _append(self, k: int, seed: int, attempt: dict) -> None:
        line = {**attempt, "scene": k, "seed": seed}
        with self.lock:
            with open(self.attempts_path, "a") as f:
                f.write(json.dumps(line) + "\n")
                f.flush()
            if self.on_attempt:
                self.on_attempt(line)

    def _run_scene(self, k: int, seed: int, d: Path) -> dict:
        stop_leftover_launch(d)  # a run killed hard may have left its roslaunch going
        shutil.rmtree(d, ignore_errors=True)  # an unfinished scene starts again from its seed
        code = code_version()
        summary = self.episode(
            self.spec.fruit,
            self.spec.count,
            seed,
            d,
            timeout_s=self.spec.minutes_per_scene * 60,
            on_attempt=lambda a: self._append(k, seed, a),
            extra_args=self.spec.launch_args(),
            stop=self.stop,
            realism=self.spec.realism,
        )
        if d.is_dir():  # a resumed table may mix commits: each scene says which code it ran
            (d / CODE_VERSION_FILE).write_text(code + "\n")
        return summary

    def run(self, resume: bool = False, jobs: int = 1) -> dict:
        self._check_spec(resume)
        self._rewrite_attempts()
        todo = [(k, s, d) for k, s, d in self.scenes() if not scene_finished(d)]
        t0 = time.time()
        bar = tqdm(
            total=len(self.scenes()),
            initial=len(self.scenes()) - len(todo),
            desc=f"experiment {self.spec.fruit}",
            unit="scene",
            file=sys.stderr,
            disable=not self.progress,
        )

        def done(summary):
            bar.update(1)
            bar.set_postfix(placed=summary.get("placed"), stop=str(summary.get("stop_reason"))[:30])

        if jobs <= 1:
            for t in todo:
                done(self._run_scene(*t))
        else:  # each episode on its own master and port (run_episode picks a free one)
            pool = ThreadPoolExecutor(max_workers=jobs)
            try:
                for future in as_completed([pool.submit(self._run_scene, *t) for t in todo]):
                    done(future.result())
            finally:  # killed or failed: the running launches end, the waiting scenes never start
                self.stop.set()
                pool.shutdown(wait=True, cancel_futures=True)
        bar.close()
        self._rewrite_attempts()
        summary = self.summary(time.time() - t0)
        (self.out / "summary.json").write_text(json.dumps(summary, indent=1) + "\n")
        from fruitpack.experiments.report import write_report

        write_report(self.out, summary, read_jsonl(self.attempts_path))
        return summary

    def report_finished(self) -> dict:
        """The summary and report of the scenes finished so far, running nothing (the scenes'
        own files are only read: a run may still be going)."""
        from fruitpack.experiments.report import write_report

        summary = self.summary(0.0)
        if summary["scenes_finished"]:
            lines = [
                {**a, "scene": k, "seed": seed}
                for k, seed, d in self.scenes()
                if scene_finished(d)
                for a in read_jsonl(d / "attempts.jsonl")
            ]
            write_report(self.out, summary, lines)
        return summary

    def summary(self, run_wall_s: float) -> dict:
        """SPEC's metrics over the finished scenes (unfinished ones are listed, not counted)."""
        scenes, lines, done = [], [], []
        for k, seed, d in self.scenes():
            s = json.loads((d / "summary.json").read_text()) if (d / "summary.json").exists() else {}
            finished = scene_finished(d)
            scenes.append(
                {
                    "scene": k,
                    "seed": seed,
                    "fruit": self.spec.fruit,
                    "count": self.spec.count,
                    "finished": finished,
                    "stop_reason": s.get("stop_reason", "not run"),
                    "attempts": s.get("attempts", 0),
                    "trials": s.get("trials", 0),
                    "placed": s.get("placed", 0),
                    "placed_in_cells": s.get("placed_in_cells"),
                    "reflexes": s.get("reflexes", 0),
                    "bruised_placed": s.get("bruised_placed"),
                    "wall_s": s.get("wall_s"),
                    "code": _read_code_version(d),
                }
            )
            if finished:
                lines += read_jsonl(d / "attempts.jsonl")
                done.append(s)
        present = self.spec.count * len(done)
        wall = sum(s.get("wall_s", 0.0) for s in done)
        m = summarise(lines, present, unattempted(done))
        if done and all("placed_in_cells" in s for s in done):
            with_truth(m, sum(s["placed_in_cells"] for s in done), lines)
            for key in ("left_in_crate", "dropped_outside", "cells_shared"):
                m[key] = sum(s.get(key, 0) for s in done)
            if all("impact_episodes" in s for s in done):
                with_damage(m, merge_damage(done))
        m.update(provenance(self.spec.realism))
        m.update(
            spec=self.spec.stored(),
            scenes=scenes,
            code=sorted({sc["code"] for sc in scenes if sc["finished"] and sc["code"]}),
            scenes_finished=len(done),
            fruit_present=present,
            wall_s=wall,
            run_wall_s=run_wall_s,
            wall_per_attempt_total_s=wall / m["trials"] if m["trials"] else None,
        )
        if self.spec.protocol == "vgn":
            # VGN's Data: success rate = mean grasp label x 100, percent cleared = successes over
            # objects placed in the scenes x 100 (a grasp here succeeds when its fruit is placed).
            m["vgn_success_rate_pct"] = 100.0 * m["success_rate"]
            m["vgn_percent_cleared_pct"] = 100.0 * m["placed"] / present if present else 0.0
        return m
