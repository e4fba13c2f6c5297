"""Experiments: many scenes through the whole pipeline, protocols, ablations, the thesis's table."""

from fruitpack.experiments.runner import Experiment, ExperimentSpec

__all__ = ["Experiment", "ExperimentSpec"]
