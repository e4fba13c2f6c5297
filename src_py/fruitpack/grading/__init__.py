"""Grading as it packs (issue 33), ROS-free: the defects a fruit carries on its skin, the grade
they give it under the standard of fruitpack_description/config/grading.yaml, and its best side.
The simulation draws defects (fruitpack.sim.defects) and grades its truth with this package; the
pipeline grades what its inspection sees with the same rules."""

from fruitpack.grading.standard import Defect, GradingStandard, best_side, load_standard, side_clearance

__all__ = ["Defect", "GradingStandard", "best_side", "load_standard", "side_clearance"]
