"""The grasp detector's settings (fruitpack.yaml `grasping`, and motion.z_offset for the
pre-grasp), built once at the edge (a node from the parameter server, the CLI from the file)
and passed down whole: no grasping module reads a file."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, replace

TARGET_POLICIES = ("first", "best")


@dataclass(frozen=True)
class SelectionSettings:
    """What `scoring.select` drops and how it rescores (thesis 3.3, eq. 3.3)."""

    score_weight_a: float  # finger collisions
    score_weight_b: float  # collateral grasps
    under_table_filter: bool  # drop grasps whose approach points up (SPEC's under-table rule)
    remove_body_collisions: bool  # drop a hand body in the cloud, and a finger with over max_finger_points
    max_finger_points: int  # -1: fingers only scored (the thesis)
    remove_workcell_collisions: bool  # drop hand or fingers in the known crate, table or tray
    max_pad_rise: float | None  # m: pads ending further above the target's widest section; None: off
    approach_back: float  # m: the pre-grasp's distance back along the approach (motion.z_offset)


@dataclass(frozen=True)
class GraspingSettings:
    generator: str  # network | geometric
    target_candidates: int  # with no target id given, the most exposed fruit considered
    target_policy: str  # first | best
    workcell_back_off: float  # m: how far a candidate in the workcell may move back along its approach
    max_deepen: float  # m: how far a clear candidate may go deeper (scoring.deepen)
    selection: SelectionSettings

    def __post_init__(self):
        if self.target_policy not in TARGET_POLICIES:
            raise ValueError(f"target_policy must be one of {TARGET_POLICIES}, not '{self.target_policy}'")

    @staticmethod
    def from_mapping(config: Mapping) -> GraspingSettings:
        """config: fruitpack.yaml's mapping (a node's from the parameter server)."""
        g = config["grasping"]
        rise = g.get("max_pad_rise")
        return GraspingSettings(
            generator=str(g["generator"]),
            target_candidates=int(g["target_candidates"]),
            target_policy=str(g["target_policy"]),
            workcell_back_off=float(g["workcell_back_off"]),
            max_deepen=float(g["max_deepen"]),
            selection=SelectionSettings(
                score_weight_a=float(g["score_weight_a"]),
                score_weight_b=float(g["score_weight_b"]),
                under_table_filter=bool(g["under_table_filter"]),
                remove_body_collisions=bool(g["remove_body_collisions"]),
                max_finger_points=int(g["max_finger_points"]),
                remove_workcell_collisions=bool(g["remove_workcell_collisions"]),
                max_pad_rise=None if rise is None else float(rise),
                approach_back=float(config["motion"]["z_offset"]),
            ),
        )

    @staticmethod
    def from_config() -> GraspingSettings:
        """from_mapping of fruitpack.yaml as the file says (the CLI's edge)."""
        from fruitpack.config import load_config

        return GraspingSettings.from_mapping(load_config())

    def changed(self, **fields) -> GraspingSettings:
        """A copy with fields of either level changed (selection's by their own names)."""
        ours = {k: v for k, v in fields.items() if k in GraspingSettings.__dataclass_fields__}
        theirs = {k: v for k, v in fields.items() if k in SelectionSettings.__dataclass_fields__}
        unknown = set(fields) - set(ours) - set(theirs)
        if unknown:
            raise ValueError(f"unknown grasping settings: {', '.join(sorted(unknown))}")
        return replace(self, selection=replace(self.selection, **theirs), **ours)
