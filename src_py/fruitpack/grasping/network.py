"""The grasp network, Contact-GraspNet's representation in our own PyTorch: a PointNet++-style
backbone (set abstraction down, feature propagation back to every input point) with per-point
heads for contact confidence, approach vector a, baseline vector b and width (in bins).

A point p predicted as a contact gives the grasp (SPEC convention): closing axis y = b
(orthogonalised to a), approach z = a, x = y cross z, TCP = p + (w / 2) b, the midpoint of the
contacts. Inputs are the target's local region (LOCAL_RADIUS around the target's centroid),
NUM_POINTS points centred on their mean, as CGN runs on a segment's region."""

from __future__ import annotations

import numpy as np
import torch
import torch.nn as nn
import torch.nn.functional as F

from fruitpack.grasping.generators import GraspGenerator

NUM_POINTS = 2048
LOCAL_RADIUS = 0.12  # m
WIDTH_BINS = torch.linspace(0.0, 0.08, 11)  # bin edges; the centres are the predicted widths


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
    """points (B, N, C), idx (B, ...) -> (B, ..., C)."""
    B = points.shape[0]
    flat = idx.reshape(B, -1)
    out = torch.gather(points, 1, flat[..., None].expand(-1, -1, points.shape[-1]))
    return out.reshape(*idx.shape, points.shape[-1])


def ball_query(xyz: torch.Tensor, centres: torch.Tensor, radius: float, k: int) -> torch.Tensor:
    """(B, S, k) indices of up to k points within radius of each centre (the nearest ones;
    short groups repeat their nearest point)."""
    d = torch.cdist(centres, xyz)  # (B, S, N)
    dist, idx = d.topk(k, dim=-1, largest=False)
    nearest = idx[..., :1].expand_as(idx)
    return torch.where(dist <= radius, idx, nearest)


class SetAbstraction(nn.Module):
    def __init__(self, n: int, radius: float, k: int, in_ch: int, mlp):
        super().__init__()
        self.n, self.radius, self.k = n, radius, k
        layers, c = [], in_ch + 3
        for out in mlp:
            layers += [nn.Conv2d(c, out, 1), nn.BatchNorm2d(out), nn.ReLU()]
            c = out
        self.mlp = nn.Sequential(*layers)

    def forward(self, xyz, feats):
        centres = gather(xyz, farthest_point_sample(xyz, self.n))
        idx = ball_query(xyz, centres, self.radius, self.k)
        local = (gather(xyz, idx) - centres[:, :, None]) / self.radius  # (B, S, k, 3)
        group = local if feats is None else torch.cat([local, gather(feats, idx)], dim=-1)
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

    def forward(self, xyz_fine, xyz_coarse, feats_fine, feats_coarse):
        d, idx = torch.cdist(xyz_fine, xyz_coarse).topk(3, dim=-1, largest=False)
        w = 1.0 / (d + 1e-8)
        w = w / w.sum(-1, keepdim=True)
        interp = (gather(feats_coarse, idx) * w[..., None]).sum(2)
        x = interp if feats_fine is None else torch.cat([interp, feats_fine], dim=-1)
        return self.mlp(x.transpose(1, 2)).transpose(1, 2)


class ContactGraspNet(nn.Module):
    def __init__(self):
        super().__init__()
        self.sa1 = SetAbstraction(512, 0.02, 32, 0, [32, 32, 64])
        self.sa2 = SetAbstraction(128, 0.04, 32, 64, [64, 64, 128])
        self.sa3 = SetAbstraction(32, 0.08, 32, 128, [128, 128, 256])
        self.fp3 = FeaturePropagation(256 + 128, [256, 256])
        self.fp2 = FeaturePropagation(256 + 64, [256, 128])
        self.fp1 = FeaturePropagation(128, [128, 128])
        self.head = nn.Sequential(
            nn.Conv1d(128, 128, 1), nn.BatchNorm1d(128), nn.ReLU(), nn.Conv1d(128, 1 + 3 + 3 + len(WIDTH_BINS) - 1, 1)
        )

    def forward(self, xyz: torch.Tensor):
        """xyz (B, N, 3) centred -> contact logits (B, N), approach (B, N, 3), baseline (B, N, 3)
        (both unit, baseline orthogonal to approach), width logits (B, N, bins)."""
        x1, f1 = self.sa1(xyz, None)
        x2, f2 = self.sa2(x1, f1)
        x3, f3 = self.sa3(x2, f2)
        f2 = self.fp3(x2, x3, f2, f3)
        f1 = self.fp2(x1, x2, f1, f2)
        f0 = self.fp1(xyz, x1, None, f1)
        out = self.head(f0.transpose(1, 2)).transpose(1, 2)
        a = F.normalize(out[..., 1:4], dim=-1)
        b = out[..., 4:7]
        b = F.normalize(b - (b * a).sum(-1, keepdim=True) * a, dim=-1)
        return out[..., 0], a, b, out[..., 7:]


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


def local_region(
    points: np.ndarray, target: np.ndarray, rng: np.random.Generator, n: int = NUM_POINTS
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The target's local region as the network's input: indices into `points` (n, with
    repeats when fewer), the centred coordinates and the centre."""
    centre = points[target].mean(axis=0)
    near = np.nonzero(np.linalg.norm(points - centre, axis=1) < LOCAL_RADIUS)[0]
    idx = rng.choice(near, size=n, replace=len(near) < n)
    mean = points[idx].mean(axis=0)
    return idx, (points[idx] - mean).astype(np.float32), mean


def predictions_to_grasps(xyz: np.ndarray, mean: np.ndarray, logit, a, b, wlog):
    """Per-point predictions (one cloud) -> (poses (N, 4, 4) in the input's frame, widths, scores)."""
    from fruitpack.grasping.candidates import frame_from_axes

    score = torch.sigmoid(logit).numpy()
    w = width_centres()[wlog.argmax(-1)].numpy()
    a, b = a.numpy(), b.numpy()
    contact = xyz + mean
    tcp = contact + (w / 2)[:, None] * b
    return frame_from_axes(a, b, tcp), w, score


class ContactGraspNetGenerator(GraspGenerator):
    """The trained network behind the generator interface: the target's local region (or
    `region="scene"`: SCENE_POINTS of the whole cloud) in, the `top_k` most confident contacts
    on the target out as grasps in the cloud's frame, opened CLEARANCE wider than the
    predicted width each side, scored by the contact confidence."""

    name = "network"

    SCENE_POINTS = 8192

    def __init__(self, weights=None, top_k: int = 256, min_score: float = 0.02, region: str = "local", seed: int = 0):
        from fruitpack import paths

        if region not in ("local", "scene"):
            raise ValueError("region must be 'local' or 'scene'")
        weights = paths.MODELS_DIR / "grasp_net.pt" if weights is None else weights
        self.model = ContactGraspNet()
        self.model.load_state_dict(torch.load(weights, map_location="cpu", weights_only=True))
        self.model.eval()
        self.top_k, self.min_score, self.region, self.seed = top_k, min_score, region, seed

    def generate(self, points, target, T_world_cam, image=None):
        from fruitpack.grasping.candidates import GraspSet, opening_for
        from fruitpack.grasping.scoring import gripper_geometry

        points = np.asarray(points, float)
        target = np.asarray(target, bool)
        if int(target.sum()) < 20:
            out = GraspSet.empty()
            out.info["reason"] = f"the target has {int(target.sum())} points (at least 20 needed)"
            return out
        rng = np.random.default_rng(self.seed)
        if self.region == "local":
            idx, xyz, mean = local_region(points, target, rng)
        else:
            idx = rng.choice(len(points), size=self.SCENE_POINTS, replace=len(points) < self.SCENE_POINTS)
            mean = points[idx].mean(axis=0)
            xyz = (points[idx] - mean).astype(np.float32)
        with torch.no_grad():
            logit, a, b, wlog = (t[0] for t in self.model(torch.from_numpy(xyz)[None]))
        poses, widths, scores = predictions_to_grasps(xyz, mean, logit, a, b, wlog)
        keep = np.nonzero(target[idx] & (scores >= self.min_score))[0]
        keep = keep[np.argsort(-scores[keep], kind="stable")]
        # a point drawn twice gives the same grasp twice
        _, first = np.unique(idx[keep], return_index=True)
        keep = keep[np.sort(first)][: self.top_k]
        if not len(keep):
            out = GraspSet.empty()
            out.info["reason"] = f"no contact on the target scored at least {self.min_score}"
            return out
        return GraspSet(
            poses[keep],
            opening_for(widths[keep], gripper_geometry().max_opening),
            scores[keep],
            {"candidates_tried": int(target[idx].sum())},
        )
