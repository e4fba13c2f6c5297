"""The `network` generator: the trained grasp network behind the generator interface.

The runtime is ONNX Runtime on `models/grasp_net.onnx` with the sampling and grouping computed
in C++ (network_sampling), so the GPU machine needs no torch; `backend="torch"` runs the same
weights from `grasp_net.pt` in PyTorch (the comparison test and the benchmark's torch figure).
Several targets go through one batched run (generate_many)."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from fruitpack.grasping.candidates import GraspSet
from fruitpack.grasping.generators import GraspGenerator
from fruitpack.grasping.network_sampling import INDEX_INPUTS, local_region, predictions_to_grasps, sample

BACKENDS = ("onnx", "torch")
ONNX_NAME = "grasp_net.onnx"
WEIGHTS_NAME = "grasp_net.pt"
MIN_TARGET_POINTS = 20


class OnnxGraspNet:
    """grasp_net.onnx in ONNX Runtime: regions (B, N, 3) -> the four outputs, NumPy."""

    def __init__(self, path: Path, threads: int = 0):
        import onnxruntime as ort

        if not Path(path).exists():
            raise FileNotFoundError(f"grasp network {path} not found (fruitpack train-grasp writes it)")
        options = ort.SessionOptions()
        if threads:
            options.intra_op_num_threads = threads
        providers = [p for p in ("CUDAExecutionProvider", "CPUExecutionProvider") if p in ort.get_available_providers()]
        self.session = ort.InferenceSession(str(path), options, providers=providers)
        names = [i.name for i in self.session.get_inputs()]
        if names != ["xyz", *INDEX_INPUTS]:
            raise ValueError(f"{path} takes {names}, not xyz and the sampling indices {list(INDEX_INPUTS)}")

    def __call__(self, xyz: np.ndarray, indices: dict[str, np.ndarray]):
        return self.session.run(None, {"xyz": xyz, **indices})


class TorchGraspNet:
    """grasp_net.pt in PyTorch on the same indices (or, indices None, its own torch sampling)."""

    def __init__(self, path: Path):
        import torch

        from fruitpack.grasping.network import ContactGraspNet

        self.torch = torch
        self.model = ContactGraspNet()
        self.model.load_state_dict(torch.load(path, map_location="cpu", weights_only=True))
        self.model.eval()

    def __call__(self, xyz: np.ndarray, indices: dict[str, np.ndarray] | None):
        torch = self.torch
        with torch.no_grad():
            x = torch.from_numpy(xyz)
            if indices is None:
                out = self.model(x)
            else:
                out = self.model.forward_sampled(x, *(torch.from_numpy(indices[k]) for k in INDEX_INPUTS))
        return [t.numpy() for t in out]


class ContactGraspNetGenerator(GraspGenerator):
    """The target's local region (or `region="scene"`: SCENE_POINTS of the whole cloud) in, the
    `top_k` most confident contacts on the target out as grasps in the cloud's frame, scored by
    the contact confidence (the opening: opening_for the predicted width)."""

    name = "network"

    SCENE_POINTS = 8192

    def __init__(
        self,
        model: Path | None = None,
        top_k: int = 256,
        min_score: float = 0.02,
        region: str = "local",
        seed: int = 0,
        backend: str = "onnx",
        threads: int = 0,
    ):
        """model: the .onnx (backend onnx) or .pt (torch) file; models/'s shipped one if None."""
        from fruitpack import paths

        if region not in ("local", "scene"):
            raise ValueError("region must be 'local' or 'scene'")
        if backend not in BACKENDS:
            raise ValueError(f"backend must be one of {BACKENDS}, not '{backend}'")
        name = ONNX_NAME if backend == "onnx" else WEIGHTS_NAME
        path = Path(model) if model is not None else paths.MODELS_DIR / name
        self.net = OnnxGraspNet(path, threads) if backend == "onnx" else TorchGraspNet(path)
        self.backend = backend
        self.top_k, self.min_score, self.region, self.seed = top_k, min_score, region, seed

    def region_of(self, points: np.ndarray, target: np.ndarray):
        rng = np.random.default_rng(self.seed)
        if self.region == "local":
            return local_region(points, target, rng)
        idx = rng.choice(len(points), size=self.SCENE_POINTS, replace=len(points) < self.SCENE_POINTS)
        mean = points[idx].mean(axis=0)
        return idx, (points[idx] - mean).astype(np.float32), mean

    def generate(self, points, target, T_world_cam, image=None):
        return self.generate_many(points, [target], T_world_cam, image)[0]

    def generate_many(self, points, targets: Sequence[np.ndarray], T_world_cam, image=None) -> list[GraspSet]:
        """One batched forward pass over every target's region."""
        points = np.asarray(points, float)
        targets = [np.asarray(t, bool) for t in targets]
        out: list[GraspSet | None] = [None] * len(targets)
        regions = []
        for i, t in enumerate(targets):
            if int(t.sum()) < MIN_TARGET_POINTS:
                out[i] = GraspSet.empty()
                out[i].info["reason"] = f"the target has {int(t.sum())} points (at least {MIN_TARGET_POINTS} needed)"
            else:
                regions.append((i, *self.region_of(points, t)))
        if regions:
            xyz = np.stack([r[2] for r in regions])
            logit, a, b, wlog = self.net(xyz, sample(xyz))
            for k, (i, idx, x, mean) in enumerate(regions):
                out[i] = self._grasps(targets[i], idx, x, mean, logit[k], a[k], b[k], wlog[k])
        return out

    def _grasps(self, target, idx, xyz, mean, logit, a, b, wlog) -> GraspSet:
        from fruitpack.grasping.candidates import opening_for
        from fruitpack.grasping.scoring import gripper_geometry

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
