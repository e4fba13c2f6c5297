"""Benchmarks registry behind `fruitpack bench` and `make bench`.

Each benchmark is a function returning the SPEC figures (ours_ms, reference, reference_ms,
ratio, target_ratio, target_ms, plus its own keys); it registers itself with @benchmark.
They live in the repository's `benchmarks/` folder (reference implementations there are
never imported by the product) and are loaded on first use.
"""

from __future__ import annotations

import importlib.util
import json
import sys
import time
from collections.abc import Callable, Iterable

import numpy as np

from fruitpack import paths

BENCHMARKS: dict[str, Callable[[], dict]] = {}
BENCHMARK_DIR = paths.REPO_ROOT / "benchmarks"


def load_benchmarks() -> dict[str, Callable[[], dict]]:
    for path in sorted(BENCHMARK_DIR.glob("bench_*.py")):
        name = f"fruitpack_benchmarks.{path.stem}"
        if name in sys.modules:
            continue
        spec = importlib.util.spec_from_file_location(name, path)
        module = importlib.util.module_from_spec(spec)
        sys.modules[name] = module
        spec.loader.exec_module(module)
    return BENCHMARKS


def figures(ours_ms=None, reference=None, reference_ms=None, target_ratio=None, target_ms=None, **extra) -> dict:
    """The SPEC's benchmark record; ratio = reference_ms / ours_ms, null without a reference."""
    ratio = reference_ms / ours_ms if (reference_ms and ours_ms) else None
    return {
        "ours_ms": ours_ms,
        "reference": reference,
        "reference_ms": reference_ms,
        "ratio": ratio,
        "target_ratio": target_ratio,
        "target_ms": target_ms,
        **extra,
    }


def median_ms(fn: Callable[[], object], repeats: int = 5) -> float:
    """Median wall time of `repeats` calls of fn, in milliseconds."""
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append((time.perf_counter() - t0) * 1000)
    return float(np.median(times))


def benchmark(name: str):
    def register(fn: Callable[[], dict]) -> Callable[[], dict]:
        BENCHMARKS[name] = fn
        return fn

    return register


def run_benchmarks(names: Iterable[str] | None = None, out_dir=None) -> dict:
    load_benchmarks()
    names = list(names or BENCHMARKS)
    unknown = [n for n in names if n not in BENCHMARKS]
    if unknown:
        raise ValueError(f"unknown benchmark(s) {unknown}; known: {sorted(BENCHMARKS)}")
    result = {"benchmarks": {}}
    for name in names:
        print(f"bench: {name} ...", file=sys.stderr)
        result["benchmarks"][name] = BENCHMARKS[name]()
    out_dir = paths.RESULTS_DIR / "bench" if out_dir is None else out_dir
    out_dir.mkdir(parents=True, exist_ok=True)
    (out_dir / "bench.json").write_text(json.dumps(result, indent=2) + "\n")
    return result
