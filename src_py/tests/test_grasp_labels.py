"""The grasp network's training labels: analytic antipodal grasps on the true fruit shapes,
verified in MuJoCo, mapped to observed points within 5 mm (gen-grasp-data)."""

from pathlib import Path

import numpy as np
import pytest

from fruitpack.datasets import grasp_shards
from fruitpack.datasets import grasps as grasp_data
from fruitpack.evaluation import grasp_labels as L
from fruitpack.grasping.candidates import frame_from_axes
from fruitpack.workcell import crate


def test_positive_grasps_are_antipodal_on_the_apple_and_point_down(lone_apple):
    world = lone_apple()
    labels = L.label_scene(world, np.random.default_rng(0))
    pos = np.nonzero(labels.positive)[0]
    assert len(pos) >= 100, f"{len(pos)} positives for a lone apple in the open"
    ((f, g),) = L.fruit_geoms(world)
    size = world.model.geom_size[g]
    R, c = world.data.geom_xmat[g].reshape(3, 3), world.data.geom_xpos[g]
    contacts, baselines = labels.contacts()
    local = (contacts[pos] - c) @ R  # (N, 2, 3) in the ellipsoid's frame
    on_surface = np.abs(np.sqrt(np.sum((local / size) ** 2, axis=2)) - 1.0) * size.min()
    assert on_surface.max() < 1e-4, f"contacts up to {on_surface.max() * 1e3:.2f} mm off the surface"
    normals = local / size**2
    normals = (normals / np.linalg.norm(normals, axis=2, keepdims=True)) @ R.T
    # the outward normal at each contact points away from the other contact
    cos = np.sum(normals * -baselines[pos], axis=2)
    assert cos.min() >= np.cos(np.radians(L.FRICTION_CONE_DEG)) - 1e-6
    assert np.all(labels.poses[pos, 2, 2] < 0), "every positive approaches from above"
    assert np.all(labels.widths[pos] <= 0.08)


def test_a_wall_rules_out_grasps_that_reach_into_it(lone_apple):
    lo, hi = crate().inner_bounds()
    centre = lone_apple()
    against = lone_apple(xy=[(lo[0] + hi[0]) / 2, lo[1] + 0.04])  # against the crate's -y wall
    n_centre = L.label_scene(centre, np.random.default_rng(0)).positive.sum()
    wall = L.label_scene(against, np.random.default_rng(0))
    pos = np.nonzero(wall.positive)[0]
    assert 0 < len(pos) < 0.7 * n_centre
    # Those left keep the hand's 0.204 m side off the wall: closing along the wall (world x).
    assert np.median(np.abs(wall.poses[pos, 0, 1])) > 0.9


def test_positive_labels_hold_in_mujoco_trials(lone_apple):
    world = lone_apple(seed=3)
    labels = L.label_scene(world, np.random.default_rng(0))
    outcomes = grasp_data.verify_labels(world, labels, np.random.default_rng(1), trials=5)
    assert len(outcomes) == 5 and sum(outcomes) >= 4, outcomes


def test_points_within_five_mm_of_a_contact_take_its_grasp():
    pose = frame_from_axes(np.array([0.0, 0.0, -1.0]), np.array([1.0, 0.0, 0.0]), np.array([0.4, -0.2, 0.1]))
    labels = L.GraspLabels(pose, np.array([0.06]), np.array([0]), np.array([True]))
    contacts, _ = labels.contacts()
    pts = np.array(
        [
            contacts[0, 0] + [0, 0, 0.003],
            contacts[0, 1] + [0, 0.004, 0],
            contacts[0, 0] + [0, 0, 0.008],
            [0.4, -0.2, 0.1],
        ]
    )
    lab = grasp_data.point_labels(pts, labels)
    assert lab["contact"].tolist() == [True, True, False, False]
    # baseline: from this contact towards the other one
    assert np.allclose(lab["baseline"][0], [1, 0, 0]) and np.allclose(lab["baseline"][1], [-1, 0, 0])
    assert np.allclose(lab["approach"][:2], [0, 0, -1]) and np.allclose(lab["width"][:2], 0.06)


def test_a_scene_gives_labelled_regions_in_the_camera_frame():
    samples, outcomes, info = grasp_data.generate_scene(grasp_data.GRASP_SEED_START, trials=1)
    assert info["kind"] == "apple" and info["positives"] > 0
    assert len(samples) >= grasp_data.VIEWS * 2
    for s in samples:
        assert s["points"].shape == (grasp_data.REGION_POINTS, 3)
        assert 0.25 < np.median(s["points"][:, 2]) < 0.7  # metres in front of the camera
        a = s["approach"][s["contact"]].astype(np.float32)
        assert np.allclose(np.linalg.norm(a, axis=1), 1.0, atol=2e-3)
    assert sum(s["contact"].sum() for s in samples) > 50
    # approaches point away from the camera (into the crate): +z of the optical frame
    a = np.concatenate([s["approach"][s["contact"]] for s in samples]).astype(np.float32)
    assert np.mean(a[:, 2] > 0) > 0.95


def test_grasp_data_refuses_evaluation_seeds(tmp_path: Path):
    with pytest.raises(ValueError, match="1,200,000|1200000"):
        grasp_data.generate(2, 100, tmp_path)


def _settled(kind, count, seed, realism="nominal", layout="random"):
    from fruitpack.sim.world import SimWorld

    world = SimWorld.build(kind, count, seed, layout=layout, realism=realism, robot="free_hand")
    world.settle()
    return world


def test_positive_grasps_on_irregular_meshes_are_antipodal_on_their_hulls():
    """Field realism's apples are convex meshes: the contacts lie on the hull and its face
    normals there are within the friction cone of the closing line."""
    from fruitpack.evaluation.surface import _hull

    world = _settled("apple", 3, 1_200_010, realism="field")
    try:
        labels = L.label_scene(world, np.random.default_rng(0))
        pos = np.nonzero(labels.positive)[0]
        assert len(pos) >= 30, f"{len(pos)} positives on 3 field apples"
        contacts, baselines = labels.contacts()
        cos_cone = np.cos(np.radians(L.FRICTION_CONE_DEG))
        hulls = {f: _hull(world.model, world.data, g) for f, g in L.fruit_geoms(world)}
        for i in pos:
            eq = hulls[int(labels.fruit[i])].equations
            for c, b in zip(contacts[i], baselines[i]):
                signed = eq[:, :3] @ c + eq[:, 3]
                assert abs(signed.max()) < 1e-6, f"a contact {signed.max() * 1e3:.3f} mm off the hull"
                face = int(np.argmax(signed))  # the face the contact lies on
                assert eq[face, :3] @ -b >= cos_cone - 1e-6
    finally:
        world.close()


def test_banana_labels_stay_off_the_tips_and_the_stem():
    """Stem-aware: no grasp on a banana's end pieces (each a sixth of its length), where the
    stem is and where a grasp would lever the fruit; without the rule there are some."""
    world = _settled("banana", 1, 3)  # lying in the open, across the crate
    try:
        body = world.fruit_body_ids[0]
        R, c = world.data.xmat[body].reshape(3, 3), world.data.xpos[body]
        length = world.scene.fruits[0].size[0]

        def along(poses):  # each TCP along the banana's length (its body x), m
            return ((poses[:, :3, 3] - c) @ R)[:, 0]

        labels = L.label_scene(world, np.random.default_rng(0))
        aware = along(labels.poses[labels.positive])
        assert len(aware) >= 10, len(aware)
        end_piece = length / 2 - length / 6  # the inner edge of an end piece from the middle
        assert np.abs(aware).max() < end_piece, (np.abs(aware).max(), end_piece)
        # the rule, not the shape, keeps them there: without it there are candidates on the ends
        plain, _, _ = L.candidate_grasps(world, np.random.default_rng(0), stem_aware=False)
        assert np.abs(along(plain)).max() > end_piece
        assert np.abs(along(labels.poses)).max() < end_piece
    finally:
        world.close()


def test_a_heap_drops_bananas_onto_each_other():
    """The heap layout (training data: touching, overlapping bananas): its fruit touch one
    another far more than the same bananas dropped anywhere."""

    def fruit_contacts(layout):
        world = _settled("banana", 6, 1_200_003, layout=layout)
        try:
            d, owner = world.data, world._geom_to_fruit
            pairs = {
                tuple(sorted((int(owner[d.contact[k].geom1]), int(owner[d.contact[k].geom2]))))
                for k in range(d.ncon)
                if owner[d.contact[k].geom1] >= 0
                and owner[d.contact[k].geom2] >= 0
                and owner[d.contact[k].geom1] != owner[d.contact[k].geom2]
            }
            return len(pairs)
        finally:
            world.close()

    heap, spread = fruit_contacts("heap"), fruit_contacts("random")
    assert heap >= 3 and heap > spread, (heap, spread)


def test_grasp_data_resumes_a_killed_run_and_holds_out_by_block(tmp_path: Path, monkeypatch):
    """Blocks of one scene here: a block whose record is missing (killed mid-block) is made
    again on resume, the finished one is kept as it was; the split follows the block number."""
    monkeypatch.setattr(grasp_shards, "BLOCK", 1)
    monkeypatch.setattr(grasp_shards, "HELD_OUT_EVERY", 2)
    seed = grasp_data.GRASP_SEED_START + 2  # blocks 2 (train) and 3 (held out)
    kw = dict(workers=1, trials=0, realism="nominal", reach=False, progress=False)
    first = grasp_data.generate(2, seed, tmp_path, **kw)
    assert first["scenes"] == 2 and first["samples"] > 0
    kept, lost = grasp_shards.shard_path(tmp_path, 2), grasp_shards.shard_path(tmp_path, 3)
    stamp = kept.stat().st_mtime_ns
    lost.with_suffix(".json").unlink()  # block 3 never finished
    again = grasp_data.generate(2, seed, tmp_path, **kw)
    assert again["scenes"] == 2 and again["samples"] == first["samples"]
    assert kept.stat().st_mtime_ns == stamp, "a finished block was made again"
    parts = grasp_shards.split(tmp_path)
    assert parts == {"train": [kept], "held_out": [lost]}
    assert again["held_out_shards"] == [lost.name]
