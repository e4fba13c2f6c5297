"""Writing an evaluation's results: one JSON line per outcome and the summary, side by side."""

import json
from collections.abc import Iterable
from dataclasses import asdict
from pathlib import Path


def write_results(out: Path, stem: str, outcomes: Iterable, summary: dict) -> None:
    """out/stem.jsonl (each outcome, a dataclass, as a line) and out/stem.json (the summary)."""
    out.mkdir(parents=True, exist_ok=True)
    with open(out / f"{stem}.jsonl", "w") as f:
        for o in outcomes:
            f.write(json.dumps(asdict(o)) + "\n")
    (out / f"{stem}.json").write_text(json.dumps(summary, indent=1) + "\n")
