"""`fruitpack eval-nbv`: one next-best-view step per view policy on crate scenes where the top
view leaves the target partly occluded, measured against the simulation's true fruit surfaces.

Per scene (seeds from `seed` up, below the training seeds; a seed whose top view shows no fruit
partly is skipped, and the next one taken): settle, render the top view with the sensor model,
register its cloud (C++), pick the target (the most visible fruit whose top-view visibility,
visible over unoccluded silhouette pixels, lies in `VISIBILITY`). The NextBestViewPlanner (what
the node runs) scores every reachable candidate once per gain, and each policy
(fruitpack.nbv.policy) chooses on the same scene: `top` takes no second view, `list` the first
candidate not visited, `random` one drawn with the scene's seed, `gain` the best gain. Each
chosen view is rendered once and fused with the top view's cloud; coverage is the share of the
target's true surface with a target point of the cloud within `COVERAGE_RADIUS`.

With grasps on, the best grasp on the target is tried with the free-floating hand on a fresh
copy of the scene once per cloud: the top view's (policy `top`), and for every chosen view the
fused cloud and that view's cloud alone (`fused_vs_last`). Policies that chose the same view
share its render and trials."""

from __future__ import annotations

import dataclasses
import sys
import time
from collections import Counter
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
from tqdm import tqdm

from fruitpack.datasets import TRAINING_SEED_START
from fruitpack.evaluation.surface import coverage, surface_samples
from fruitpack.nbv.fusion import CloudFusion
from fruitpack.nbv.gain import METHODS, box_shares
from fruitpack.nbv.planner import NextBestViewPlanner
from fruitpack.nbv.policy import POLICIES, choose_view
from fruitpack.nbv.settings import NbvSettings, load_nbv_settings
from fruitpack.nbv.views import reachable_views
from fruitpack.results import write_results
from fruitpack.stats import paired_difference, wilson_interval

FRUIT_PER_SCENE = 15
VISIBILITY = (0.3, 0.85)
MAX_SEEDS_PER_SCENE = 20  # seeds tried before giving up on finding a partly occluded target
ORACLE = "oracle"  # not a policy a robot can run: it knows what each view would show


@dataclass
class PolicyOutcome:
    view: str  # "" when it took no second view
    reason: str
    gain: float  # of the chosen view, by the gain it was scored with
    coverage_after: float
    latency_ms: float  # the policy's decision: the gains (gain policies) and the choice
    success: bool | None = None  # the grasp from the fused cloud (top: from the top view's)
    success_last: bool | None = None  # the grasp from the chosen view's cloud alone


@dataclass
class NbvSceneOutcome:
    seed: int
    target: int  # fruit index
    visibility: float  # of the target in the top view
    coverage_before: float
    list_view: str  # the view the predefined order takes
    box_share: float = 0.0  # the target's box over the image, at most over the candidates (thesis gain's bound)
    gains: dict[str, dict[str, float]] = field(default_factory=dict)  # gain -> candidate -> gain
    gains_ms: dict[str, float] = field(default_factory=dict)  # gain -> time to score every candidate
    policies: dict[str, PolicyOutcome] = field(default_factory=dict)


def policy_names(policies, gains, primary: str, oracle: bool = False) -> list[str]:
    """The policies run, `gain` scored with the primary gain and `gain:<name>` with each other;
    with `oracle`, also the view that adds the most coverage (every candidate rendered)."""
    names = [p for p in POLICIES if p in policies]
    if "gain" in policies:
        names += [f"gain:{g}" for g in gains if g != primary]
    return names + ([ORACLE] if oracle else [])


def world_cloud(frame, target: int):
    """The frame's registered cloud in world and in the camera frame, and the target's labels on
    it (its true mask, as cloud_fusion labels them)."""
    from fruitpack import _core

    K = frame.intrinsics.K
    points, _ = _core.CloudRegistration().process(frame.depth, K)
    gate = _core.CloudFusionOptions().label_depth_gate
    labels = _core.labels_from_mask(points, K, (frame.instances == target + 1).astype(np.uint8), gate).astype(bool)
    T = frame.camera_pose
    return points @ T[:3, :3].T + T[:3, 3], points, labels


def pick_target(world, frame, visibility=VISIBILITY):
    """(fruit index, visibility) of the most visible fruit the top view shows partly, or None."""
    silhouettes = world.silhouette_areas("top_view")
    visible = np.bincount(frame.instances.ravel(), minlength=len(silhouettes) + 1)[1:]
    share = np.where(silhouettes > 0, visible / np.maximum(silhouettes, 1), 0.0)
    ok = np.flatnonzero((share >= visibility[0]) & (share <= visibility[1]))
    if len(ok) == 0:
        return None
    best = ok[np.argmax(share[ok])]
    return int(best), float(share[best])


class NbvEvaluation:
    def __init__(
        self,
        fruit: str,
        settings: NbvSettings | None = None,
        views=None,
        grasps: bool = False,
        generator: str | None = None,
        realism: str = "nominal",
        policies=POLICIES,
        gains=None,
        oracle: bool = False,
    ):
        self.fruit = fruit
        self.realism = realism
        self.settings = settings or load_nbv_settings()
        self.gains = list(gains) if gains else [self.settings.gain.method]
        bad = [g for g in self.gains if g not in METHODS] + [p for p in policies if p not in POLICIES]
        if bad:
            raise ValueError(f"unknown gain or policy: {', '.join(bad)}")
        self.policies = policy_names(policies, self.gains, self.settings.gain.method, oracle)
        self.views = views if views is not None else reachable_views(self.settings)
        self.grasps = grasps
        self.detector = None
        if grasps:
            from fruitpack.grasping.detection import detector_from_config

            self.detector = detector_from_config(generator)

    def _build(self, seed: int):
        from fruitpack.sim.world import SimWorld

        world = SimWorld.build(self.fruit, FRUIT_PER_SCENE, seed, robot="free_hand", realism=self.realism)
        world.settle()
        return world

    def _score(self, planner: NextBestViewPlanner, gain: str, W: int, H: int, visited):
        """(the choice of policy gain with this gain, candidate -> gain, ms)."""
        s = self.settings
        planner.settings = dataclasses.replace(s, policy="gain", gain=dataclasses.replace(s.gain, method=gain))
        res = planner.choose(W, H, visited)
        return res, dict(zip(res.names, (float(g) for g in res.gains))), res.latency_ms

    def run_scene(self, seed: int) -> NbvSceneOutcome | None:
        """The outcome on this seed, or None when its top view shows no fruit partly."""
        world = self._build(seed)
        clouds = {}  # view -> (world cloud, frame) of the views rendered
        try:
            top = world.render("top_view", rng=np.random.default_rng(seed))
            picked = pick_target(world, top)
            if picked is None:
                return None
            target, vis = picked
            surface = surface_samples(world, target)
            pts_w, pts_c, top_flags = world_cloud(top, target)
            before = coverage(surface, pts_w[top_flags])
            K, W, H = top.intrinsics.K, top.intrinsics.width, top.intrinsics.height
            planner = NextBestViewPlanner(self.settings, self.views)
            planner.add_view(pts_c, top.camera_pose, K, top.instances, target + 1)
            visited = [self.settings.initial_view]
            names = [v.name for v in self.views]
            poses = {v.name: v.pose for v in self.views}
            shares = box_shares(pts_w[top_flags], np.array(list(poses.values())), K, W, H)
            out = NbvSceneOutcome(seed, target, vis, before, "", float(shares.max()) if len(shares) else 0.0)
            chosen = {}  # policy -> (view name or "", reason, gain, ms)
            for gain in self.gains:
                res, scores, ms = self._score(planner, gain, W, H, visited)
                out.gains[gain], out.gains_ms[gain] = scores, ms
                out.list_view = res.list_view or ""
                key = "gain" if gain == self.settings.gain.method else f"gain:{gain}"
                if key in self.policies:
                    view = res.view.name if res.view else ""
                    chosen[key] = (view, res.reason, scores.get(view, 0.0), ms)
            primary = out.gains.get(self.settings.gain.method, next(iter(out.gains.values())))
            rng = np.random.default_rng(seed)
            for policy in ("top", "list", "random"):
                if policy in self.policies:
                    t0 = time.perf_counter()
                    c = choose_view(names, None, self.settings.min_gain, visited, policy, rng)
                    ms = (time.perf_counter() - t0) * 1e3
                    view = "" if c.index is None else names[c.index]
                    chosen[policy] = (view, c.reason, primary.get(view, 0.0), ms)

            def see(view):
                """Render the view once; its cloud, frame and the coverage fused with the top's."""
                if view not in clouds:
                    eye = poses[view][:3, 3]
                    world.set_view_camera(eye, eye + poses[view][:3, 2], "top_view")
                    frame = world.render("top_view", rng=np.random.default_rng(seed + 1))
                    n_w, _, flags = world_cloud(frame, target)
                    fused, fused_flags = self._fuse([(pts_w, top_flags), (n_w, flags)])
                    clouds[view] = ((n_w, flags), frame, coverage(surface, fused[fused_flags]))
                return clouds[view]

            if ORACLE in self.policies:
                # The ceiling of one view: every open candidate rendered, the one that adds the most.
                best = max((n for n in names if n not in visited), key=lambda n: see(n)[2], default="")
                chosen[ORACLE] = (
                    best,
                    f"the most coverage of {len(names) - len(visited)} views",
                    primary.get(best, 0.0),
                    0.0,
                )
            for policy in self.policies:
                view, reason, g, ms = chosen[policy]
                after = see(view)[2] if view else before
                out.policies[policy] = PolicyOutcome(view, reason, g, after, ms)
        finally:
            world.close()
        if self.grasps:
            trials = {}
            for p in out.policies.values():
                if not p.view:
                    key = ("top",)
                    if key not in trials:
                        trials[key] = self._trial(seed, target, [(pts_w, top_flags)], top)
                    p.success = trials[key]
                    continue
                own, frame, _ = clouds[p.view]
                for key, cl in (((p.view, "fused"), [(pts_w, top_flags), own]), ((p.view, "last"), [own])):
                    if key not in trials:
                        trials[key] = self._trial(seed, target, cl, frame)
                p.success, p.success_last = trials[(p.view, "fused")], trials[(p.view, "last")]
        return out

    def _fuse(self, clouds):
        """(points, target flags) of labelled world clouds merged as cloud_fusion merges them."""
        s = self.settings
        fusion = CloudFusion(s.fusion_voxel, s.fusion_history, *s.fusion_outliers)
        for points, labels in clouds:
            fusion.add(points, labels)
        return fusion.fused()

    def _trial(self, seed: int, target: int, clouds, last) -> bool:
        """The best grasp on the target from the merged labelled `clouds` (registered, in world),
        as the loop asks for it: in the last frame's camera, the labels naming the target's
        points; tried on a fresh copy of the scene."""
        pts_w, flags = self._fuse(clouds)
        T_cw = np.linalg.inv(last.camera_pose)
        pts_c = pts_w @ T_cw[:3, :3].T + T_cw[:3, 3]
        instances = last.instances.astype(np.uint8)
        if not np.any(instances == target + 1):
            return False
        det = self.detector.detect(pts_c, last.intrinsics.K, instances, target + 1, last.camera_pose, flags)
        if not det.success:
            return False
        from fruitpack.evaluation.grasp_trial import FreeHandTrial

        world = self._build(seed)
        try:
            g = det.selection.grasps
            return bool(FreeHandTrial(world).run(last.camera_pose @ g.poses[0], float(g.widths[0]), target).success)
        finally:
            world.close()


def _rate(flags) -> tuple[float | None, list[float] | None, int]:
    flags = [bool(f) for f in flags if f is not None]
    n = len(flags)
    return (sum(flags) / n if n else None), wilson_interval(sum(flags), n), n


def summarise(outcomes: list[NbvSceneOutcome], grasps: bool) -> dict:
    """Per policy: coverage gain, grasp success (Wilson 95 %), latency, the views it took; the
    paired differences of `gain` against `list` (coverage) and `top` (grasp success), the same
    scenes on both sides; fused against last-view-only grasps on the views `gain` took."""
    names = list(outcomes[0].policies) if outcomes else []
    policies = {}
    for name in names:
        ps = [o.policies[name] for o in outcomes]
        rate, ci, n = _rate(p.success for p in ps) if grasps else (None, None, 0)
        policies[name] = {
            "coverage_gain": float(np.mean([p.coverage_after - o.coverage_before for p, o in zip(ps, outcomes)])),
            "coverage_after": float(np.mean([p.coverage_after for p in ps])),
            "grasp_success": rate,
            "grasp_success_ci95": ci,
            "trials": n,
            "latency_ms": float(np.mean([p.latency_ms for p in ps])),
            "chose_other_share": float(np.mean([p.view != o.list_view for p, o in zip(ps, outcomes)])),
            "views": dict(Counter(p.view or "-" for p in ps).most_common()),
        }
    paired = {"scenes": len(outcomes)}

    def coverage_of(name):
        return [o.policies[name].coverage_after for o in outcomes]

    for a, b in (("gain", "list"), (ORACLE, "list"), (ORACLE, "gain")):
        if {a, b} <= set(names):
            d, ci = paired_difference(coverage_of(a), coverage_of(b))
            paired.update({f"{a}_minus_{b}_coverage": d, f"{a}_minus_{b}_coverage_ci95": ci})
    if grasps and {"gain", "top"} <= set(names):
        d, ci = paired_difference(
            [float(o.policies["gain"].success) for o in outcomes], [float(o.policies["top"].success) for o in outcomes]
        )
        paired.update(gain_minus_top_success=d, gain_minus_top_success_ci95=ci)
    fused_vs_last = None
    if grasps and "gain" in names:
        both = [o.policies["gain"] for o in outcomes if o.policies["gain"].view]
        if both:
            d, ci = paired_difference([float(p.success) for p in both], [float(p.success_last) for p in both])
            fused, fused_ci, _ = _rate(p.success for p in both)
            last, last_ci, _ = _rate(p.success_last for p in both)
            fused_vs_last = {
                "fused_success": fused,
                "fused_success_ci95": fused_ci,
                "last_success": last,
                "last_success_ci95": last_ci,
                "scenes": len(both),
                "fused_minus_last": d,
                "fused_minus_last_ci95": ci,
            }
    gains_ms = {
        g: float(np.mean([o.gains_ms[g] for o in outcomes])) for g in (outcomes[0].gains_ms if outcomes else {})
    }
    shares = [o.box_share for o in outcomes]
    # The thesis's gain is at most the target box's share of the image: where that is under the
    # minimum in every candidate view, no view can be chosen by that gain.
    box = {"mean": float(np.mean(shares)), "max": float(np.max(shares))} if shares else {}
    return {
        "policies": policies,
        "paired": paired,
        "fused_vs_last": fused_vs_last,
        "gains_ms": gains_ms,
        "box_share": box,
    }


def evaluate(
    fruit: str,
    scenes: int,
    seed: int,
    grasps: bool = True,
    out: Path | None = None,
    settings: NbvSettings | None = None,
    realism: str = "nominal",
    policies=POLICIES,
    gains=None,
    oracle: bool = False,
) -> dict:
    from fruitpack.sim.realism import provenance

    ev = NbvEvaluation(fruit, settings, grasps=grasps, realism=realism, policies=policies, gains=gains, oracle=oracle)
    outcomes: list[NbvSceneOutcome] = []
    s = seed
    progress = tqdm(total=scenes, desc=f"eval-nbv {fruit}", file=sys.stderr)
    misses = 0
    while len(outcomes) < scenes:
        if s >= TRAINING_SEED_START:
            raise ValueError(f"evaluation seeds must stay below {TRAINING_SEED_START} (the training data's)")
        o = ev.run_scene(s)
        s += 1
        if o is None:
            misses += 1
            if misses > MAX_SEEDS_PER_SCENE * scenes:
                raise RuntimeError(f"only {len(outcomes)} of {scenes} scenes had a partly occluded target")
            continue
        outcomes.append(o)
        progress.update(1)
        progress.set_postfix(
            {
                p: f"{np.mean([x.policies[p].coverage_after - x.coverage_before for x in outcomes]):+.3f}"
                for p in o.policies
            }
        )
    progress.close()
    result = summarise(outcomes, grasps)
    main = "gain" if "gain" in ev.policies else ev.policies[-1]
    top = result["policies"].get("top", {})
    result.update(
        fruit=fruit,
        scenes=scenes,
        seed=seed,
        seeds_used=[o.seed for o in outcomes],
        coverage_before=float(np.mean([o.coverage_before for o in outcomes])),
        coverage_after=result["policies"][main]["coverage_after"],
        coverage_gain=result["policies"][main]["coverage_gain"],
        success_with_nbv=result["policies"][main]["grasp_success"],
        success_without_nbv=top.get("grasp_success"),
        latency_ms=result["policies"][main]["latency_ms"],
        above_min_gain=int(sum("best gain" in o.policies[main].reason for o in outcomes)),
        settings={**asdict(ev.settings.gain), "min_gain": ev.settings.min_gain, "gains": ev.gains},
        box_share={
            **result["box_share"],
            "scenes_over_min_gain": sum(o.box_share >= ev.settings.min_gain for o in outcomes),
        },
        **provenance(realism),
    )
    if out is not None:
        write_results(out, f"eval_nbv_{fruit}", outcomes, result)
        from fruitpack.evaluation.nbv_plot import plot_outcomes

        plot_outcomes(out / f"eval_nbv_{fruit}.png", outcomes, result)
    return result
