"""The grasp network's pieces: sampling and grouping, output shapes and conventions, the grasp
built from a contact, and that it learns (one cloud overfit)."""

import numpy as np
import torch

from fruitpack.grasping.network import (
    ContactGraspNet,
    ball_query,
    farthest_point_sample,
    grasp_loss,
    predictions_to_grasps,
    width_centres,
)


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
    a = torch.tensor([[0.0, 0.0, 1.0]])
    b = torch.tensor([[0.0, 1.0, 0.0]])
    wlog = torch.full((1, 10), -5.0)
    wlog[0, 7] = 5.0  # width bin 7: 0.06 m
    poses, widths, scores = predictions_to_grasps(xyz, np.array([0.1, 0.0, 0.0]), torch.tensor([2.0]), a, b, wlog)
    assert widths[0] == width_centres()[7].item() == np.float32(0.06)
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

    assert make_generator("network").model.training is False  # loads models/grasp_net.pt
    result = evaluate("apple", 20, 500, "network", perception="model")
    assert result["scenes"] == 20
    assert result["success_rate"] >= 0.85, result
