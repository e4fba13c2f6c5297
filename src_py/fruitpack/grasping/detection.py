"""The grasp detector behind the grasp service (thesis 3.3), ROS-free: the scene cloud, the
segmentation and a target instance in; the generator's candidates on the target, scored for
collisions (by the rt machine's service, or here) and selected; the best grasp out, or why
there is none."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from fruitpack.grasping.candidates import GraspSet
from fruitpack.grasping.registry import make_generator
from fruitpack.grasping.scoring import CloudCounts, Selection, back_off_from_workcell, deepen, select
from fruitpack.grasping.settings import GraspingSettings

PICK_REGION_MARGIN = 0.01  # m beyond the crate's inner walls (a fruit leaning on the rim)

# (grasps, points, target flags) -> (N, 3) body, finger, collateral counts
CountFn = Callable[[GraspSet, np.ndarray, np.ndarray], np.ndarray]


def pixel_values(points: np.ndarray, image: np.ndarray, K: np.ndarray, outside=0) -> np.ndarray:
    """The image's value at each cloud point's (camera frame) pixel; `outside` for points
    behind the camera or projecting off the image."""
    z = points[:, 2]
    with np.errstate(divide="ignore", invalid="ignore"):
        u = np.round(K[0, 0] * points[:, 0] / z + K[0, 2])
        v = np.round(K[1, 1] * points[:, 1] / z + K[1, 2])
    h, w = image.shape[:2]
    inside = (z > 0) & (u >= 0) & (u < w) & (v >= 0) & (v < h)
    values = np.full(len(points), outside, dtype=image.dtype)
    values[inside] = image[v[inside].astype(int), u[inside].astype(int)]
    return values


def target_flags(points: np.ndarray, mask: np.ndarray, K: np.ndarray) -> np.ndarray:
    """Cloud points (camera frame) that project into the mask."""
    return pixel_values(points, mask.astype(bool), K, False)


def by_exposure(instances: np.ndarray) -> list:
    """Instance ids, the one covering the most pixels first."""
    counts = np.bincount(instances.ravel(), minlength=2)
    counts[0] = 0
    order = np.argsort(-counts, kind="stable")
    return [int(i) for i in order if counts[i] > 0]


@dataclass
class Detection:
    success: bool
    message: str
    target_id: int = 0
    selection: Selection | None = None
    candidates: int = 0
    target_flags: np.ndarray | None = None  # per cloud point: the target's
    outside_pick_region: bool = False

    @property
    def finger_collision(self) -> bool:
        return bool(self.selection is not None and len(self.selection.grasps) and self.selection.counts[0, 1] > 0)


def crate_pick_region(crate) -> tuple[np.ndarray, np.ndarray]:
    """The crate's inside in x and y (world), PICK_REGION_MARGIN wider: where targets may lie."""
    lo, hi = crate.inner_bounds()
    return lo[:2] - PICK_REGION_MARGIN, hi[:2] + PICK_REGION_MARGIN


def detector_from_config(generator: str | None = None, **kwargs) -> GraspDetector:
    """The detector as fruitpack.yaml and workcell.yaml configure it, the crate as its pick
    region (the CLI's and the evaluations' edge; a node builds its own from the parameter server)."""
    from fruitpack.grasping.settings import GraspingSettings
    from fruitpack.workcell import crate

    return GraspDetector(GraspingSettings.from_config(), crate_pick_region(crate()), generator, **kwargs)


class GraspDetector:
    def __init__(
        self,
        settings: GraspingSettings,
        pick_region: tuple | None = None,
        generator: str | None = None,
        count_fn: CountFn | None = None,
        modified_score: bool = True,
        min_target_points: int = 20,
    ):
        """target_id 0 lets the detector choose among settings.target_candidates most exposed
        fruit: target_policy "first" takes the most exposed one that has a grasp, "best" the one
        whose best grasp scores highest after selection. `pick_region` (lo, hi) corners in x and
        y, world (crate_pick_region), or None for anywhere: a target whose points' centroid lies
        outside it is not grasped (an oblique view sees the tray as well, and fruit already
        placed there are segmented like any other). `generator`: settings.generator's unless
        given. `settings` may be replaced while running (dynamic_reconfigure)."""
        self.settings = settings
        self.pick_region = None if pick_region is None else tuple(np.asarray(c, float)[:2] for c in pick_region)
        self.generator = make_generator(generator or settings.generator)
        self.modified_score = modified_score
        self.min_target_points = min_target_points
        self.count_fn = CloudCounts() if count_fn is None else count_fn
        self.workcell_boxes = None  # the keep-out boxes grasps must clear (None: workcell.yaml's)

    def set_workcell(self, workcell: dict) -> None:
        """The workcell in force changed (a crate measured where it was put back): the pick
        region and the boxes grasps must clear follow it. `workcell`: a workcell.yaml mapping."""
        from fruitpack.workcell import crate, static_boxes

        self.pick_region = crate_pick_region(crate(workcell))
        self.workcell_boxes = static_boxes(keep_out=True, cfg=workcell)

    def detect(
        self,
        points: np.ndarray,
        K: np.ndarray,
        instances: np.ndarray,
        target_id: int,
        T_world_cam: np.ndarray,
        target_points: np.ndarray | None = None,
    ) -> Detection:
        """target_points: with a target_id, which points are its (a fused cloud's labels, which
        carry the target's points seen from earlier views); else those projecting into its mask."""
        points = np.asarray(points, float).reshape(-1, 3)
        if target_points is not None and (not target_id or np.shape(target_points) != (len(points),)):
            return Detection(False, "target points need a target id and one flag per point")
        if len(points) == 0:
            return Detection(False, "the cloud is empty")
        bad = int(np.count_nonzero(~np.all(np.isfinite(points), axis=1)))
        if bad:
            return Detection(False, f"the cloud has {bad} non-finite points (a registered cloud has none)")
        if instances.ndim != 2 or instances.size == 0:
            return Detection(False, "the segmentation has no instance image")
        n_instances = int(instances.max())
        if target_id != 0:
            if not np.any(instances == target_id):
                return Detection(False, f"unknown target id {target_id} (the segmentation has {n_instances} instances)")
            return self._detect_one(points, K, instances, target_id, T_world_cam, target_points)
        order = by_exposure(instances)
        if not order:
            return Detection(False, "the segmentation found no fruit")
        settings = self.settings
        # The settings.target_candidates most exposed fruit in the pick region. Under "best" all
        # of them are generated in one batch (a generator that batches runs once); "first" stops
        # at the first with a grasp, so it generates one by one.
        prepared: list[tuple[int, np.ndarray | Detection]] = []
        for tid in order:
            if len(prepared) == settings.target_candidates:
                break
            pre = self._prepare(points, K, instances, tid, T_world_cam)
            if isinstance(pre, Detection) and pre.outside_pick_region:
                continue  # fruit in the tray do not take the places of the crate's
            prepared.append((tid, pre))
        considered = len(prepared)
        batched = {}
        if settings.target_policy != "first":
            ready = [(tid, f) for tid, f in prepared if not isinstance(f, Detection)]
            batched = dict(
                zip([t for t, _ in ready], self.generator.generate_many(points, [f for _, f in ready], T_world_cam))
            )
        tried, candidates, best = [], 0, None
        for tid, pre in prepared:
            if isinstance(pre, Detection):
                det = pre
            else:
                grasps = batched[tid] if tid in batched else self.generator.generate(points, pre, T_world_cam)
                det = self._select(points, tid, T_world_cam, pre, grasps)
            candidates += det.candidates
            if det.success:
                if settings.target_policy == "first":
                    det.candidates = candidates
                    return det
                if best is None or det.selection.grasps.scores[0] > best.selection.grasps.scores[0]:
                    best = det
            else:
                tried.append(det.message)
        if best is not None:
            best.candidates = candidates
            return best
        if not considered:
            return Detection(False, "the segmentation found no fruit in the crate", order[0], None, candidates)
        return Detection(
            False,
            f"none of the {len(tried)} most exposed fruit has a grasp: " + "; ".join(tried),
            order[0],
            None,
            candidates,
        )

    def _detect_one(self, points, K, instances, target_id, T_world_cam, target_points=None) -> Detection:
        pre = self._prepare(points, K, instances, target_id, T_world_cam, target_points)
        if isinstance(pre, Detection):
            return pre
        grasps = self.generator.generate(points, pre, T_world_cam)
        return self._select(points, target_id, T_world_cam, pre, grasps)

    def _prepare(self, points, K, instances, target_id, T_world_cam, target_points=None) -> np.ndarray | Detection:
        """The target's flags per point, or the Detection that says why it is not grasped."""
        flags = (
            target_flags(points, instances == target_id, K)
            if target_points is None
            else np.asarray(target_points, bool)
        )
        if flags.sum() < self.min_target_points:
            return Detection(
                False,
                f"target {target_id} has {int(flags.sum())} cloud points (at least {self.min_target_points} needed)",
                target_id,
            )
        if self.pick_region is not None:
            centre = T_world_cam[:3, :3] @ points[flags].mean(axis=0) + T_world_cam[:3, 3]
            lo, hi = self.pick_region
            if np.any(centre[:2] < lo) or np.any(centre[:2] > hi):
                return Detection(
                    False,
                    f"target {target_id} lies outside the crate (centre at x {centre[0]:.3f}, "
                    f"y {centre[1]:.3f} m in world)",
                    target_id,
                    outside_pick_region=True,
                )
        return flags

    def _select(self, points, target_id, T_world_cam, flags, grasps) -> Detection:
        """The generator's grasps on the target, backed off the workcell, deepened, scored for
        collisions and selected."""
        if not len(grasps):
            return Detection(
                False,
                f"the {self.generator.name} generator found no grasp on target {target_id}"
                + (f": {grasps.info['reason']}" if "reason" in grasps.info else ""),
                target_id,
            )
        s = self.settings
        sel_s = s.selection
        in_workcell = None
        if sel_s.remove_workcell_collisions:
            grasps, moved, in_workcell = back_off_from_workcell(
                grasps, T_world_cam, s.workcell_back_off, sel_s.approach_back, boxes=self.workcell_boxes
            )
            grasps.info["backed_off"] = moved
        # Deeper only where selection checks the hand against the cloud (not the thesis's ablation).
        if s.max_deepen > 0 and sel_s.remove_body_collisions:
            grasps, depth = deepen(
                grasps,
                points,
                flags,
                T_world_cam,
                s.max_deepen,
                self.count_fn,
                sel_s.max_finger_points,
                sel_s.approach_back,
                boxes=self.workcell_boxes,
            )
            grasps.info["deepened"] = int(np.count_nonzero(depth))
        counts = self.count_fn(grasps, points, flags)
        sel = select(
            grasps,
            points,
            flags,
            T_world_cam,
            sel_s,
            modified_score=self.modified_score,
            counts=counts,
            in_workcell=in_workcell,
            boxes=self.workcell_boxes,
        )
        if not len(sel.grasps):
            return Detection(
                False,
                f"no grasp on target {target_id} survives selection ({len(grasps)} candidates: "
                f"{sel.removed_under_table} from under the table, {sel.removed_workcell} into the "
                f"workcell, {sel.removed_body_collision} with body collisions, {sel.removed_high} holding the fruit above "
                f"its widest section)",
                target_id,
                sel,
                len(grasps),
                flags,
            )
        return Detection(
            True, f"{len(sel.grasps)} of {len(grasps)} candidates kept", target_id, sel, len(grasps), flags
        )
