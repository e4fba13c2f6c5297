"""Benchmarks registry behind `fruitpack bench` and `make bench`.

Each benchmark is a function returning the SPEC figures (ours_ms, reference, reference_ms,
ratio, target_ratio, target_ms); it registers itself with @benchmark. Later parts add theirs
(cloud_registration, ilqr_dispose, collision_scoring, ...).
"""

from __future__ import annotations

import json
from typing import Callable, Dict, Iterable, Optional

from fruitpack import paths

BENCHMARKS: Dict[str, Callable[[], dict]] = {}


def benchmark(name: str):
    def register(fn: Callable[[], dict]) -> Callable[[], dict]:
        BENCHMARKS[name] = fn
        return fn

    return register


def run_benchmarks(names: Optional[Iterable[str]] = None, out_dir=None) -> dict:
    names = list(names or BENCHMARKS)
    unknown = [n for n in names if n not in BENCHMARKS]
    if unknown:
        raise ValueError(f"unknown benchmark(s) {unknown}; known: {sorted(BENCHMARKS)}")
    result = {"benchmarks": {name: BENCHMARKS[name]() for name in names}}
    out_dir = paths.RESULTS_DIR / "bench" if out_dir is None else out_dir
    out_dir.mkdir(parents=True, exist_ok=True)
    (out_dir / "bench.json").write_text(json.dumps(result, indent=2) + "\n")
    return result
