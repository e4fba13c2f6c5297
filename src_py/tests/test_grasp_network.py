"""The grasp network's pieces: sampling and grouping (torch's and the C++ core's), output shapes
and conventions, the grasp built from a contact, that it learns (one cloud overfit), and that
its ONNX export run by ONNX Runtime gives what torch gives on the same sampled indices."""

import subprocess
import sys

import numpy as np
import pytest
import torch

from fruitpack.grasping.network import (
    ContactGraspNet,
    ball_query,
    export_onnx,
    farthest_point_sample,
    grasp_loss,
    sample_torch,
    width_centres,
)
from fruitpack.grasping.network_sampling import INDEX_INPUTS, predictions_to_grasps, sample


def test_farthest_points_spread_and_ball_query_stays_within_the_radius():
    torch.manual_seed(0)
    xyz = torch.rand(1, 500, 3)
    idx = farthest_point_sample(xyz, 20)
    picked = xyz[0, idx[0]]
    assert len(set(idx[0].tolist())) == 20
    assert torch.cdist(picked, picked).add(torch.eye(20) * 9).min() > 0.15  # well spread in a unit cube
    groups = ball_query(xyz, picked[None], 0.2, 16)
    d = torch.cdist(picked[None], xyz)[0].gather(1, groups[0])
    assert d.max() <= 0.2 + 1e-6


def test_outputs_follow_the_conventions():
    net = ContactGraspNet().eval()
    xyz = torch.randn(2, 2048, 3) * 0.03
    with torch.no_grad():
        logit, a, b, w = net(xyz)
    assert logit.shape == (2, 2048) and a.shape == b.shape == (2, 2048, 3) and w.shape == (2, 2048, 10)
    assert torch.allclose(a.norm(dim=-1), torch.ones(2, 2048), atol=1e-5)
    assert (a * b).sum(-1).abs().max() < 1e-5  # baseline orthogonal to approach


def test_a_contact_gives_the_spec_grasp_frame():
    xyz = np.array([[0.0, 0.0, 0.0]])
    a = np.array([[0.0, 0.0, 1.0]])
    b = np.array([[0.0, 1.0, 0.0]])
    wlog = np.full((1, 10), -5.0)
    wlog[0, 7] = 5.0  # width bin 7: 0.06 m
    poses, widths, scores = predictions_to_grasps(xyz, np.array([0.1, 0.0, 0.0]), np.array([2.0]), a, b, wlog)
    assert widths[0] == pytest.approx(width_centres()[7].item(), abs=1e-7) and widths[0] == pytest.approx(
        0.06, abs=1e-7
    )
    np.testing.assert_allclose(poses[0, :3, 3], [0.1, 0.03, 0.0], atol=1e-6)  # TCP between the contacts
    np.testing.assert_allclose(poses[0, :3, :3], np.eye(3), atol=1e-6)
    assert 0.88 < scores[0] < 0.89


def test_it_learns_one_cloud():
    torch.manual_seed(0)
    xyz = torch.randn(1, 1024, 3) * 0.03
    contact = xyz[..., 2] > 0.03
    approach = torch.tensor([0.0, 0.0, -1.0]).expand(1, 1024, 3)
    baseline = torch.tensor([1.0, 0.0, 0.0]).expand(1, 1024, 3)
    width = torch.full((1, 1024), 6)
    net = ContactGraspNet()
    opt = torch.optim.Adam(net.parameters(), 3e-3)
    losses = []
    for _ in range(20):
        loss, _ = grasp_loss(net(xyz), contact, approach, baseline, width)
        opt.zero_grad()
        loss.backward()
        opt.step()
        losses.append(float(loss))
    assert losses[-1] < 0.3 * losses[0], losses


def test_training_batches_turn_labels_with_the_points():
    from fruitpack.training.grasp import batch_of

    rng = np.random.default_rng(0)
    # 150 contact pairs 4 cm apart; each contact's baseline leads to its partner
    p = rng.normal(0, 0.03, (2, 150, 3)) + [0, 0, 0.5]
    u = rng.normal(size=(2, 150, 3))
    u /= np.linalg.norm(u, axis=2, keepdims=True)
    pts = np.concatenate([p, p + 0.04 * u], axis=1).astype(np.float32)
    base = np.concatenate([u, -u], axis=1).astype(np.float16)
    data = {
        "points": pts,
        "contact": np.ones((2, 300), bool),
        "baseline": base,
        "approach": np.tile([0, 0, 1.0], (2, 300, 1)).astype(np.float16),
        "width": np.full((2, 300), 0.04, np.float16),
    }
    xyz, contact, a, b, wbin = batch_of(data, np.array([0, 1]), rng, 300)
    assert torch.allclose(xyz.mean(1), torch.zeros(2, 3), atol=1e-6)
    # turned about the optical axis only: the approach along +z stays, and the baseline still
    # leads from each contact to its (turned) partner
    assert torch.allclose(a, torch.tensor([0.0, 0.0, 1.0]).expand_as(a), atol=1e-3)
    for k in range(2):
        gap = torch.cdist(xyz[k] + 0.04 * b[k], xyz[k]).min(1).values
        assert gap.max() < 1e-4
    assert torch.all(wbin == 5)  # 0.04 m: the bin from 0.040 to 0.048


def test_the_shipped_network_grasps_held_out_apples():
    """The shipped weights through the whole path eval-grasps takes (the shipped segmentation
    model, selection, the free-floating hand's trial) on 20 scenes training never saw."""
    from fruitpack.evaluation.grasps import evaluate
    from fruitpack.grasping.registry import make_generator

    assert make_generator("network").backend == "onnx"  # runs models/grasp_net.onnx
    result = evaluate("apple", 20, 500, "network", perception="model")
    assert result["scenes"] == 20
    assert result["success_rate"] >= 0.85, result


def _regions(batch=3, seed=1):
    """Fruit-sized blobs: a 3 cm sphere's cap and a floor, 2048 points each, centred."""
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(batch):
        d = rng.normal(size=(1200, 3))
        cap = 0.03 * d / np.linalg.norm(d, axis=1, keepdims=True)
        cap = cap[cap[:, 2] < 0.01]
        floor = np.column_stack([rng.uniform(-0.08, 0.08, (2, 2048)).T, np.full(2048, 0.03)])
        pts = np.concatenate([cap, floor])[:2048] + rng.normal(0, 0.001, (2048, 3))
        out.append(pts - pts.mean(axis=0))
    return np.stack(out).astype(np.float32)


def test_the_core_samples_and_groups_as_the_torch_code_does():
    """Same centres in the same order; the same sets of group members and of nearest three."""
    xyz = _regions()
    ours = sample(xyz)
    theirs = dict(zip(INDEX_INPUTS, (t.numpy() for t in sample_torch(torch.from_numpy(xyz)))))
    for k in ("sa1_centres", "sa2_centres", "sa3_centres"):
        assert np.array_equal(ours[k], theirs[k]), k
    for k in ("sa1_groups", "sa2_groups", "sa3_groups", "fp3_index", "fp2_index", "fp1_index"):
        width = ours[k].shape[-1]
        a, b = ours[k].reshape(-1, width), theirs[k].reshape(-1, width)
        same = np.mean([set(x) == set(y) for x, y in zip(a, b)])
        assert same >= 0.999, (k, same)  # a tie at a group's edge may go either way
    # The weights against exact float64 inverse distances (torch's cdist goes through a matrix
    # product, off by about 1e-5 m for near points, so it is no reference for them).
    levels = [xyz.astype(np.float64)]
    for i in (1, 2, 3):
        levels.append(np.take_along_axis(levels[-1], ours[f"sa{i}_centres"][..., None], axis=1))
    for i in (3, 2, 1):
        fine, coarse, idx = levels[i - 1], levels[i], ours[f"fp{i}_index"]
        near = np.take_along_axis(coarse[:, None], idx[..., None], axis=2)  # (B, N, 3, 3)
        w = 1.0 / (np.linalg.norm(near - fine[:, :, None], axis=-1) + 1e-8)
        np.testing.assert_allclose(ours[f"fp{i}_weight"], w / w.sum(-1, keepdims=True), atol=1e-4)


def test_onnx_runtime_gives_what_torch_gives_on_the_same_indices(tmp_path):
    ort = pytest.importorskip("onnxruntime")
    pytest.importorskip("onnx")
    torch.manual_seed(0)
    net = ContactGraspNet().eval()
    for m in net.modules():  # batch norm statistics away from the identity, as trained weights have
        if isinstance(m, (torch.nn.BatchNorm1d, torch.nn.BatchNorm2d)):
            m.running_mean.uniform_(-0.5, 0.5)
            m.running_var.uniform_(0.5, 2.0)
    path = tmp_path / "net.onnx"
    export_onnx(net, path)
    assert not net.training  # the export leaves the network in eval
    session = ort.InferenceSession(str(path), providers=["CPUExecutionProvider"])
    for batch in (1, 5):  # exported with 2: the batch is dynamic
        xyz = _regions(batch, seed=batch)
        idx = sample(xyz)
        got = session.run(None, {"xyz": xyz, **idx})
        with torch.no_grad():
            want = net.forward_sampled(torch.from_numpy(xyz), *(torch.from_numpy(idx[k]) for k in INDEX_INPUTS))
        for g, w in zip(got, want):
            np.testing.assert_allclose(g, w.numpy(), atol=1e-4)


def test_the_network_generator_runs_without_torch():
    """The generator as a node makes it, on a cloud: ONNX Runtime and the C++ sampling only."""
    code = """
import sys
import numpy as np
from fruitpack.grasping.registry import make_generator
rng = np.random.default_rng(0)
d = rng.normal(size=(3000, 3))
apple = 0.035 * d / np.linalg.norm(d, axis=1, keepdims=True) + [0.0, 0.0, 0.5]
floor = np.column_stack([rng.uniform(-0.1, 0.1, (2, 3000)).T, np.full(3000, 0.535)])
points = np.concatenate([apple[apple[:, 2] < 0.51], floor])
target = np.arange(len(points)) < int((apple[:, 2] < 0.51).sum())
sets = make_generator("network").generate_many(points, [target, target], np.eye(4))
assert len(sets) == 2 and len(sets[0]) == len(sets[1]) > 0, [len(s) for s in sets]
assert "torch" not in sys.modules, "torch was imported"
print(len(sets[0]))
"""
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr[-2000:]
    assert int(out.stdout.strip()) > 0
