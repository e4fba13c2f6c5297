"""The grasp network, Contact-GraspNet's representation in our own PyTorch: a PointNet++-style
backbone (set abstraction down, feature propagation back to every input point) with per-point
heads for contact confidence, approach vector a, baseline vector b and width (in bins).

A point p predicted as a contact gives the grasp (SPEC convention): closing axis y = b
(orthogonalised to a), approach z = a, x = y cross z, TCP = p + (w / 2) b, the midpoint of the
contacts. Inputs are the target's local region (LOCAL_RADIUS around the target's centroid),
NUM_POINTS points centred on their mean, as CGN runs on a segment's region."""

from __future__ import annotations

import torch
import torch.nn as nn
import torch.nn.functional as F

from fruitpack.grasping.network_sampling import ARCH, INDEX_INPUTS, NUM_POINTS, OUTPUTS, WIDTH_EDGES

WIDTH_BINS = torch.from_numpy(WIDTH_EDGES)  # bin edges; the centres are the predicted widths


def width_centres() -> torch.Tensor:
    return (WIDTH_BINS[1:] + WIDTH_BINS[:-1]) / 2


def farthest_point_sample(xyz: torch.Tensor, n: int) -> torch.Tensor:
    """(B, N, 3) -> (B, n) indices spread over the cloud; deterministic (starts at point 0)."""
    B, N, _ = xyz.shape
    idx = torch.zeros(B, n, dtype=torch.long, device=xyz.device)
    dist = torch.full((B, N), float("inf"), device=xyz.device)
    far = torch.zeros(B, dtype=torch.long, device=xyz.device)
    batch = torch.arange(B, device=xyz.device)
    for i in range(n):
        idx[:, i] = far
        d = ((xyz - xyz[batch, far][:, None]) ** 2).sum(-1)
        dist = torch.minimum(dist, d)
        far = dist.argmax(-1)
    return idx


def gather(points: torch.Tensor, idx: torch.Tensor) -> torch.Tensor:
    """points (B, N, C), idx (B, ...) -> (B, ..., C). One flat row gather (ONNX Gather, which
    ONNX Runtime runs faster than the GatherElements a torch.gather exports to)."""
    B, N, C = points.shape
    offsets = (torch.arange(B, device=idx.device) * N).view(B, *([1] * (idx.dim() - 1)))
    return points.reshape(B * N, C)[(idx + offsets).reshape(-1)].reshape(*idx.shape, C)


def ball_query(xyz: torch.Tensor, centres: torch.Tensor, radius: float, k: int) -> torch.Tensor:
    """(B, S, k) indices of up to k points within radius of each centre (the nearest ones;
    short groups repeat their nearest point)."""
    d = torch.cdist(centres, xyz)  # (B, S, N)
    dist, idx = d.topk(k, dim=-1, largest=False)
    nearest = idx[..., :1].expand_as(idx)
    return torch.where(dist <= radius, idx, nearest)


def nearest_three(fine: torch.Tensor, coarse: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """(B, N, 3) indices of each fine point's 3 nearest coarse points, (B, N, 3) inverse-distance
    weights summing to 1."""
    d, idx = torch.cdist(fine, coarse).topk(3, dim=-1, largest=False)
    w = 1.0 / (d + 1e-8)
    return idx, w / w.sum(-1, keepdim=True)


def sample_torch(xyz: torch.Tensor) -> tuple[torch.Tensor, ...]:
    """The graph's index inputs (network_sampling.INDEX_INPUTS order) by torch, as training
    computes them; network_sampling.sample computes the same in C++ for ONNX Runtime."""
    levels, out = [xyz], []
    for sa in ARCH:
        centres = farthest_point_sample(levels[-1], sa.centres)
        kept = gather(levels[-1], centres)
        out += [centres, ball_query(levels[-1], kept, sa.radius, sa.group)]
        levels.append(kept)
    for i in range(len(ARCH), 0, -1):
        out += list(nearest_three(levels[i - 1], levels[i]))
    return tuple(out)


class SetAbstraction(nn.Module):
    def __init__(self, in_ch: int, shape):
        super().__init__()
        self.radius = shape.radius
        layers, c = [], in_ch + 3
        for out in shape.mlp:
            layers += [nn.Conv2d(c, out, 1), nn.BatchNorm2d(out), nn.ReLU()]
            c = out
        self.mlp = nn.Sequential(*layers)

    def forward(self, xyz, feats, centre_idx, group_idx):
        """centre_idx (B, S), group_idx (B, S, k) index xyz (sample_torch or network_sampling)."""
        centres = gather(xyz, centre_idx)
        local = (gather(xyz, group_idx) - centres[:, :, None]) / self.radius  # (B, S, k, 3)
        group = local if feats is None else torch.cat([local, gather(feats, group_idx)], dim=-1)
        out = self.mlp(group.permute(0, 3, 1, 2)).max(dim=-1).values  # (B, C, S)
        return centres, out.transpose(1, 2)


class FeaturePropagation(nn.Module):
    def __init__(self, in_ch: int, mlp):
        super().__init__()
        layers, c = [], in_ch
        for out in mlp:
            layers += [nn.Conv1d(c, out, 1), nn.BatchNorm1d(out), nn.ReLU()]
            c = out
        self.mlp = nn.Sequential(*layers)

    def forward(self, feats_fine, feats_coarse, idx, w):
        """idx, w (B, N, 3): each fine point's 3 nearest coarse points and their weights."""
        interp = (gather(feats_coarse, idx) * w[..., None]).sum(2)
        x = interp if feats_fine is None else torch.cat([interp, feats_fine], dim=-1)
        return self.mlp(x.transpose(1, 2)).transpose(1, 2)


class ContactGraspNet(nn.Module):
    def __init__(self):
        super().__init__()
        c1, c2, c3 = (sa.mlp[-1] for sa in ARCH)
        self.sa1 = SetAbstraction(0, ARCH[0])
        self.sa2 = SetAbstraction(c1, ARCH[1])
        self.sa3 = SetAbstraction(c2, ARCH[2])
        self.fp3 = FeaturePropagation(c3 + c2, [256, 256])
        self.fp2 = FeaturePropagation(256 + c1, [256, 128])
        self.fp1 = FeaturePropagation(128, [128, 128])
        self.head = nn.Sequential(
            nn.Conv1d(128, 128, 1), nn.BatchNorm1d(128), nn.ReLU(), nn.Conv1d(128, 1 + 3 + 3 + len(WIDTH_BINS) - 1, 1)
        )

    def forward(self, xyz: torch.Tensor):
        """xyz (B, N, 3) centred -> contact logits (B, N), approach (B, N, 3), baseline (B, N, 3)
        (both unit, baseline orthogonal to approach), width logits (B, N, bins)."""
        return self.forward_sampled(xyz, *sample_torch(xyz))

    def forward_sampled(self, xyz, s1c, s1g, s2c, s2g, s3c, s3g, i3, w3, i2, w2, i1, w1):
        """forward with the sampling and grouping given (INDEX_INPUTS): the ONNX graph."""
        x1, f1 = self.sa1(xyz, None, s1c, s1g)
        x2, f2 = self.sa2(x1, f1, s2c, s2g)
        _, f3 = self.sa3(x2, f2, s3c, s3g)
        f2 = self.fp3(f2, f3, i3, w3)
        f1 = self.fp2(f1, f2, i2, w2)
        f0 = self.fp1(None, f1, i1, w1)
        out = self.head(f0.transpose(1, 2)).transpose(1, 2)
        a = F.normalize(out[..., 1:4], dim=-1)
        b = out[..., 4:7]
        b = F.normalize(b - (b * a).sum(-1, keepdim=True) * a, dim=-1)
        return out[..., 0], a, b, out[..., 7:]


class _Sampled(nn.Module):
    """forward_sampled as a module's forward, for the exporter."""

    def __init__(self, net: ContactGraspNet):
        super().__init__()
        self.net = net

    def forward(self, *inputs):
        return self.net.forward_sampled(*inputs)


def export_onnx(net: ContactGraspNet, path, opset: int = 17) -> None:
    """The network with its sampling as inputs (network_sampling.INDEX_INPUTS), batch and point
    counts dynamic, to an ONNX file that ONNX Runtime runs without torch."""
    import numpy as np

    from fruitpack.grasping.network_sampling import sample

    # The wrapper in eval too: the exporter restores the module's mode afterwards, and a wrapper
    # left in training would put the network's batch norms back into training with it.
    wrapped = _Sampled(net.eval()).eval()
    xyz = np.random.default_rng(0).normal(0.0, 0.03, (2, NUM_POINTS, 3)).astype(np.float32)
    idx = sample(xyz)
    args = (torch.from_numpy(xyz),) + tuple(torch.from_numpy(idx[k]) for k in INDEX_INPUTS)
    names = ("xyz",) + INDEX_INPUTS
    # every input and output has the batch first; xyz, the fp1 inputs and the outputs the points second
    dynamic = {n: {0: "batch"} for n in names + OUTPUTS}
    for n in ("xyz", "fp1_index", "fp1_weight") + OUTPUTS:
        dynamic[n][1] = "points"
    torch.onnx.export(
        wrapped,
        args,
        str(path),
        input_names=list(names),
        output_names=list(OUTPUTS),
        dynamic_axes=dynamic,
        opset_version=opset,
        dynamo=False,
    )


def grasp_loss(pred, contact, approach, baseline, width_bin, pos_weight: float = 10.0):
    """BCE on contact confidence (positives weighted), and on positive points: 1 - cos for the
    approach and the baseline, cross-entropy over width bins."""
    logit, a, b, wlog = pred
    contact = contact.float()
    bce = F.binary_cross_entropy_with_logits(logit, contact, pos_weight=torch.tensor(pos_weight))
    pos = contact > 0.5
    if pos.any():
        geo = (1 - (a[pos] * approach[pos]).sum(-1)).mean() + (1 - (b[pos] * baseline[pos]).sum(-1)).mean()
        wid = F.cross_entropy(wlog[pos], width_bin[pos])
    else:
        geo = wid = logit.sum() * 0.0
    return bce + geo + 0.5 * wid, {
        "bce": float(bce.detach()),
        "geometry": float(geo.detach()),
        "width": float(wid.detach()),
    }
