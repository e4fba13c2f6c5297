"""Next-best-view (thesis 3.5): candidate views, their information gain, the choice, fusion."""

from fruitpack.nbv.fusion import CloudFusion, voxel_downsample
from fruitpack.nbv.gain import GainSettings, ViewGains, view_gains
from fruitpack.nbv.policy import POLICIES, ViewChoice, choose_view
from fruitpack.nbv.settings import NbvSettings, load_nbv_settings
from fruitpack.nbv.views import CandidateView, candidate_views, feasible_views, sphere_views

__all__ = [
    "CloudFusion",
    "voxel_downsample",
    "GainSettings",
    "ViewGains",
    "view_gains",
    "POLICIES",
    "ViewChoice",
    "choose_view",
    "NbvSettings",
    "load_nbv_settings",
    "CandidateView",
    "candidate_views",
    "feasible_views",
    "sphere_views",
]
