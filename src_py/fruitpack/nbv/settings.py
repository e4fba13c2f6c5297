"""The next-best-view settings of fruitpack.yaml (`nbv`, and perception's minimum gain,
initial view and voxel size), in one place for the node, the loop and the evaluation."""

from __future__ import annotations

from dataclasses import dataclass

from fruitpack.config import load_config
from fruitpack.nbv.gain import GainSettings
from fruitpack.nbv.views import CandidateView, candidate_views


@dataclass(frozen=True)
class NbvSettings:
    gain: GainSettings
    min_gain: float
    initial_view: str
    fusion_history: int
    fusion_voxel: float
    candidates: dict  # nbv.candidates

    def views(self) -> list[CandidateView]:
        return candidate_views({"candidates": self.candidates}, self.initial_view)


def load_nbv_settings(config: dict | None = None, **overrides) -> NbvSettings:
    """From fruitpack.yaml; `overrides` replace GainSettings fields (method, normalisation,
    z_buffer, image_scale, rear_depth) or min_gain."""
    c = config or load_config()
    n, p = c["nbv"], c["perception"]
    gain = dict(
        method=n["method"],
        normalisation=n["normalisation"],
        z_buffer=bool(n["z_buffer"]),
        image_scale=float(n["image_scale"]),
        point_size=float(p["voxel_size"]),
        rear_depth=float(n["rear_depth"]),
    )
    min_gain = float(overrides.pop("min_gain", p["min_information_gain"]))
    gain.update(overrides)
    return NbvSettings(
        GainSettings(**gain),
        min_gain,
        p["initial_view"],
        int(n["fusion_history"]),
        float(p["voxel_size"]),
        dict(n["candidates"]),
    )
