"""`fruitpack eval-nbv`: one next-best-view step on crate scenes where the top view leaves the
target partly occluded, measured against the simulation's true fruit surfaces.

Per scene (seeds from `seed` up, below the training seeds; a seed whose top view shows no
fruit partly is skipped, and the next one taken): settle, render the top view with the sensor
model, register its cloud (C++), pick the target (the most visible fruit whose top-view
visibility, visible over unoccluded silhouette pixels, lies in `VISIBILITY`), let the
NextBestViewPlanner (what the node runs) choose among the reachable candidate views, render it and fuse the two clouds. Coverage is the share of the target's true surface (samples
every 4 mm on its geoms) with a target point of the cloud within `COVERAGE_RADIUS`.

With grasps on, the best grasp on the target is tried with the free-floating hand twice on
fresh copies of the scene: from the top view's cloud alone, and from the fused cloud seen from
the chosen view."""

from __future__ import annotations

import sys
from dataclasses import asdict, dataclass
from pathlib import Path

import mujoco
import numpy as np
from scipy.spatial import cKDTree
from tqdm import tqdm

from fruitpack.datasets import TRAINING_SEED_START
from fruitpack.nbv.fusion import CloudFusion
from fruitpack.nbv.planner import NextBestViewPlanner
from fruitpack.nbv.settings import NbvSettings, load_nbv_settings
from fruitpack.nbv.views import reachable_views
from fruitpack.results import write_results

FRUIT_PER_SCENE = 15
VISIBILITY = (0.3, 0.85)
COVERAGE_RADIUS = 0.006  # m
SURFACE_SPACING = 0.004  # m
MAX_SEEDS_PER_SCENE = 20  # seeds tried before giving up on finding a partly occluded target
SPHERE, ELLIPSOID, CAPSULE = (
    int(t) for t in (mujoco.mjtGeom.mjGEOM_SPHERE, mujoco.mjtGeom.mjGEOM_ELLIPSOID, mujoco.mjtGeom.mjGEOM_CAPSULE)
)


@dataclass
class NbvSceneOutcome:
    seed: int
    target: int  # fruit index
    visibility: float  # of the target in the top view
    view: str
    gain: float
    reason: str
    coverage_before: float
    coverage_after: float
    latency_ms: float  # gains of every candidate and the choice
    success_without_nbv: bool | None = None
    success_with_nbv: bool | None = None


def surface_samples(world, fruit: int, spacing: float = SURFACE_SPACING) -> np.ndarray:
    """Points on the fruit's true surface in world, about `spacing` apart: its ellipsoid or
    capsule geoms (the stem left out), without the parts inside another of its geoms."""
    m, d = world.model, world.data
    body = world.fruit_body_ids[fruit]
    geoms = [g for g in range(m.ngeom) if m.geom_bodyid[g] == body and not m.geom(g).name.endswith("/stem")]
    pieces = []
    for g in geoms:
        local = _geom_surface(int(m.geom_type[g]), m.geom_size[g], spacing)
        R, p = d.geom_xmat[g].reshape(3, 3), d.geom_xpos[g]
        pts = local @ R.T + p
        for h in geoms:
            if h != g:
                pts = pts[
                    ~_inside(int(m.geom_type[h]), m.geom_size[h], d.geom_xmat[h].reshape(3, 3), d.geom_xpos[h], pts)
                ]
        pieces.append(pts)
    return np.vstack(pieces)


def _unit_sphere(n: int) -> np.ndarray:
    k = np.arange(n) + 0.5
    z = 1 - 2 * k / n
    phi = np.pi * (1 + 5**0.5) * k
    r = np.sqrt(1 - z**2)
    return np.column_stack([r * np.cos(phi), r * np.sin(phi), z])


def _geom_surface(gtype: int, size: np.ndarray, spacing: float) -> np.ndarray:
    if gtype in (SPHERE, ELLIPSOID):
        axes = np.full(3, size[0]) if gtype == SPHERE else size[:3]
        area = 4 * np.pi * (np.prod(axes) ** (2 / 3))  # close enough for fruit-like ellipsoids
        return _unit_sphere(max(int(area / spacing**2), 50)) * axes
    if gtype == CAPSULE:
        r, half = size[0], size[1]
        n_ring = max(int(2 * np.pi * r / spacing), 8)
        zs = np.arange(-half, half + 1e-9, spacing)
        a = 2 * np.pi * np.arange(n_ring) / n_ring
        side = np.column_stack(
            [
                np.repeat(r * np.cos(a)[None], len(zs), 0).ravel(),
                np.repeat(r * np.sin(a)[None], len(zs), 0).ravel(),
                np.repeat(zs, n_ring),
            ]
        )
        cap = _unit_sphere(max(int(4 * np.pi * r**2 / spacing**2), 20)) * r
        caps = np.vstack([cap[cap[:, 2] > 0] + [0, 0, half], cap[cap[:, 2] < 0] - [0, 0, half]])
        return np.vstack([side, caps])
    raise ValueError(f"no surface sampler for geom type {gtype}")


def _inside(gtype, size, R, p, pts, shrink=1e-4) -> np.ndarray:
    local = (pts - p) @ R
    if gtype in (SPHERE, ELLIPSOID):
        axes = np.full(3, size[0]) if gtype == SPHERE else size[:3]
        return np.sum((local / (axes - shrink)) ** 2, axis=1) < 1.0
    if gtype == CAPSULE:
        z = np.clip(local[:, 2], -size[1], size[1])
        return np.linalg.norm(local - np.column_stack([0 * z, 0 * z, z]), axis=1) < size[0] - shrink
    return np.zeros(len(pts), bool)


def coverage(surface: np.ndarray, observed: np.ndarray, radius: float = COVERAGE_RADIUS) -> float:
    """Share of the surface samples with an observed point within `radius`."""
    if len(observed) == 0 or len(surface) == 0:
        return 0.0
    dist, _ = cKDTree(observed).query(surface, distance_upper_bound=radius)
    return float(np.mean(np.isfinite(dist)))


def world_cloud(frame):
    """The frame's registered cloud in world and in the camera frame."""
    from fruitpack import _core

    points, _ = _core.CloudRegistration().process(frame.depth, frame.intrinsics.K)
    T = frame.camera_pose
    return points @ T[:3, :3].T + T[:3, 3], points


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
    ):
        self.fruit = fruit
        self.realism = realism
        self.settings = settings or load_nbv_settings()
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

    def run_scene(self, seed: int) -> NbvSceneOutcome | None:
        """The outcome on this seed, or None when its top view shows no fruit partly."""
        world = self._build(seed)
        try:
            top = world.render("top_view", rng=np.random.default_rng(seed))
            picked = pick_target(world, top)
            if picked is None:
                return None
            target, vis = picked
            surface = surface_samples(world, target)
            fusion = CloudFusion(self.settings.fusion_voxel, self.settings.fusion_history)
            pts_w, pts_c = world_cloud(top)
            from fruitpack.grasping.detection import target_flags

            fusion.add(pts_w, target_flags(pts_c, top.instances == target + 1, top.intrinsics.K))
            before_pts, before_flags = fusion.fused()
            before = coverage(surface, before_pts[before_flags])

            K, W, H = top.intrinsics.K, top.intrinsics.width, top.intrinsics.height
            planner = NextBestViewPlanner(self.settings, self.views)
            planner.add_view(pts_c, top.camera_pose, K, top.instances, target + 1)
            choice = planner.choose(W, H, [self.settings.initial_view])
            if choice.view is None:
                return NbvSceneOutcome(seed, target, vis, "", 0.0, choice.reason, before, before, choice.latency_ms)
            view = choice.view
            eye = view.pose[:3, 3]
            world.set_view_camera(eye, eye + view.pose[:3, 2], "top_view")
            nxt = world.render("top_view", rng=np.random.default_rng(seed + 1))
            n_w, n_c = world_cloud(nxt)
            fusion.add(n_w, target_flags(n_c, nxt.instances == target + 1, nxt.intrinsics.K))
            after_pts, after_flags = fusion.fused()
            out = NbvSceneOutcome(
                seed,
                target,
                vis,
                view.name,
                float(choice.gains[choice.names.index(view.name)]),
                choice.reason,
                before,
                coverage(surface, after_pts[after_flags]),
                choice.latency_ms,
            )
        finally:
            world.close()
        if self.grasps:
            out.success_without_nbv = self._trial(seed, target, [pts_w], top)
            out.success_with_nbv = self._trial(seed, target, [pts_w, n_w], nxt)
        return out

    def _trial(self, seed: int, target: int, clouds, last) -> bool:
        """The best grasp on the target from the fused `clouds` (registered, in world), expressed
        in the last frame's camera (whose true mask tells the detector the target), tried on a
        fresh copy of the scene."""
        fusion = CloudFusion(self.settings.fusion_voxel, self.settings.fusion_history)
        for points in clouds:
            fusion.add(points)
        pts_w, _ = fusion.fused()
        T_cw = np.linalg.inv(last.camera_pose)
        pts_c = pts_w @ T_cw[:3, :3].T + T_cw[:3, 3]
        instances = last.instances.astype(np.uint8)
        if not np.any(instances == target + 1):
            return False
        det = self.detector.detect(pts_c, last.intrinsics.K, instances, target + 1, last.camera_pose)
        if not det.success:
            return False
        from fruitpack.evaluation.grasp_trial import FreeHandTrial

        world = self._build(seed)
        try:
            g = det.selection.grasps
            return bool(FreeHandTrial(world).run(last.camera_pose @ g.poses[0], float(g.widths[0]), target).success)
        finally:
            world.close()


def evaluate(
    fruit: str,
    scenes: int,
    seed: int,
    grasps: bool = True,
    out: Path | None = None,
    settings: NbvSettings | None = None,
    realism: str = "nominal",
) -> dict:
    from fruitpack.sim.realism import provenance

    ev = NbvEvaluation(fruit, settings, grasps=grasps, realism=realism)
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
        progress.set_postfix(gain=f"{np.mean([x.coverage_after - x.coverage_before for x in outcomes]):+.3f}")
    progress.close()
    before = float(np.mean([o.coverage_before for o in outcomes]))
    after = float(np.mean([o.coverage_after for o in outcomes]))
    result = {
        "fruit": fruit,
        "scenes": scenes,
        "seed": seed,
        "seeds_used": [o.seed for o in outcomes],
        "coverage_before": before,
        "coverage_after": after,
        "coverage_gain": after - before,
        "success_with_nbv": float(np.mean([o.success_with_nbv for o in outcomes])) if grasps else None,
        "success_without_nbv": float(np.mean([o.success_without_nbv for o in outcomes])) if grasps else None,
        "latency_ms": float(np.mean([o.latency_ms for o in outcomes])),
        "views": {v: sum(o.view == v for o in outcomes) for v in sorted({o.view for o in outcomes})},
        "above_min_gain": int(sum("best gain" in o.reason for o in outcomes)),
        "settings": {**asdict(ev.settings.gain), "min_gain": ev.settings.min_gain},
        **provenance(realism),
    }
    if out is not None:
        write_results(out, f"eval_nbv_{fruit}", outcomes, result)
        plot_outcomes(out / f"eval_nbv_{fruit}.png", outcomes, result)
    return result


def plot_outcomes(path: Path, outcomes: list[NbvSceneOutcome], result: dict) -> None:
    """Coverage before and after the chosen view per scene, and the gain against what it added."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (a, b) = plt.subplots(1, 2, figsize=(10, 3.8))
    k = np.arange(len(outcomes))
    a.bar(k, [o.coverage_before for o in outcomes], color="0.6", label="top view")
    a.bar(
        k,
        [o.coverage_after - o.coverage_before for o in outcomes],
        bottom=[o.coverage_before for o in outcomes],
        color="tab:green",
        label="+ chosen view",
    )
    a.set_xticks(k, [str(o.seed) for o in outcomes], rotation=90, fontsize=6)
    a.set_xlabel("scene seed")
    a.set_ylabel("share of the target's true surface seen")
    a.set_title(f"{result['fruit']}: {result['coverage_before']:.3f} -> {result['coverage_after']:.3f}")
    a.legend(fontsize=8)
    b.scatter([o.gain for o in outcomes], [o.coverage_after - o.coverage_before for o in outcomes], s=12)
    b.axvline(result["settings"]["min_gain"], color="tab:red", lw=0.8, label="minimum gain")
    b.set_xlabel(
        f"gain of the chosen view ({result['settings']['method']}, over {result['settings']['normalisation']})"
    )
    b.set_ylabel("coverage added")
    b.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
