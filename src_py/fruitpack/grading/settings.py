"""fruitpack.yaml's `grading` section as typed settings, built once at the edge and passed down."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class GradingSettings:
    """fruitpack.yaml `grading`, built once at the edge."""

    skin_cells: int
    min_defect_cells: int
    prior_correction: bool

    @staticmethod
    def from_config(config: dict | None = None) -> GradingSettings:
        from fruitpack.config import load_config

        g = (config or load_config())["grading"]
        s = GradingSettings(int(g["skin_cells"]), int(g["min_defect_cells"]), bool(g["prior_correction"]))
        if s.skin_cells < 100 or s.min_defect_cells < 1:
            raise ValueError(f"grading: skin_cells >= 100 and min_defect_cells >= 1, got {s}")
        return s
