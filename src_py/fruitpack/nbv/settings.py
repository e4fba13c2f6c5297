"""The next-best-view settings of fruitpack.yaml (`nbv`, and perception's minimum gain,
initial view and voxel size), in one place for the node, the loop and the evaluation."""

from __future__ import annotations

from dataclasses import dataclass

from fruitpack.config import load_config
from fruitpack.nbv.gain import GainSettings
from fruitpack.nbv.policy import POLICIES
from fruitpack.nbv.views import CandidateView, candidate_views


@dataclass(frozen=True)
class NbvSettings:
    gain: GainSettings
    policy: str  # fruitpack.nbv.policy.POLICIES
    random_seed: int
    min_gain: float
    initial_view: str
    fusion_history: int
    fusion_voxel: float
    fusion_outliers: tuple[int, float]  # (neighbours, radius) cloud_fusion asks of a merged point
    candidates: dict  # nbv.candidates

    def __post_init__(self):
        if self.policy not in POLICIES:
            raise ValueError(f"nbv.policy must be one of {POLICIES}, not '{self.policy}'")

    def views(self) -> list[CandidateView]:
        return candidate_views({"candidates": self.candidates}, self.initial_view)


def load_nbv_settings(config: dict | None = None, **overrides) -> NbvSettings:
    """From fruitpack.yaml; `overrides` replace GainSettings fields (method, normalisation,
    z_buffer, image_scale, rear_depth, ...), policy or min_gain."""
    c = config or load_config()
    n, p = c["nbv"], c["perception"]
    gain = dict(
        method=n["gain"],
        normalisation=n["normalisation"],
        z_buffer=bool(n["z_buffer"]),
        image_scale=float(n["image_scale"]),
        point_size=float(p["voxel_size"]),
        rear_depth=float(n["rear_depth"]),
        region_margin=float(n["region_margin"]),
        ray_stride=int(n["ray_stride"]),
    )
    min_gain = float(overrides.pop("min_gain", p["min_information_gain"]))
    policy = str(overrides.pop("policy", n["policy"]))
    gain.update(overrides)
    return NbvSettings(
        GainSettings(**gain),
        policy,
        int(n["random_seed"]),
        min_gain,
        p["initial_view"],
        int(n["fusion_history"]),
        float(p["voxel_size"]),
        (int(n["fusion_outlier_neighbours"]), float(p["outlier_radius"])),
        dict(n["candidates"]),
    )
