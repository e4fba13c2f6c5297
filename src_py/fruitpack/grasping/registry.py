"""Every grasp generator by name, as vgn/active_grasp register their policies: the method
(`network`, the Contact-GraspNet-style network) and the baseline (`geometric`, antipodal
sampling) behind one interface (fruitpack.grasping.generators.GraspGenerator). A generator's
module is imported when it is made; neither needs torch at run time (the network runs in
ONNX Runtime)."""

from __future__ import annotations

import importlib

from fruitpack.grasping.generators import GraspGenerator

# name -> (module, class)
GENERATORS: dict[str, tuple[str, str]] = {
    "network": ("fruitpack.grasping.network_generator", "ContactGraspNetGenerator"),
    "geometric": ("fruitpack.grasping.geometric", "AntipodalGraspSampler"),
}


def make_generator(name: str, **kwargs) -> GraspGenerator:
    if name not in GENERATORS:
        raise ValueError(f"unknown grasp generator '{name}'; known: {', '.join(sorted(GENERATORS))}")
    module, cls = GENERATORS[name]
    return getattr(importlib.import_module(module), cls)(**kwargs)
