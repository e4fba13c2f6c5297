"""`fruitpack eval-segmentation`: the segmenter on generated images from seeds training never
used, against the simulation's true instance masks.

Ground truth per image: every fruit with at least MIN_PIXELS visible pixels (the training
labels' rule); fruit below it are ignored (a detection of one is neither right nor wrong).
Mask AP is COCO-style: per class, predictions in score order matched greedily to the unmatched
truth of highest IoU at each threshold 0.50:0.05:0.95, 101-point interpolated precision, then
the mean over classes. Instance IoU: for each fruit at least VISIBLE_SHARE visible (visible
pixels over its unoccluded silhouette), the best IoU of any predicted mask."""

from __future__ import annotations

import json
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import cv2
import numpy as np
from tqdm import tqdm

from fruitpack.datasets import TRAINING_SEED_START
from fruitpack.datasets.yolo import MIN_PIXELS, samples
from fruitpack.sim.realism import provenance
from fruitpack.vision.segmentation import Instance, Segmenter, draw_instances

VISIBLE_SHARE = 0.7
IOU_THRESHOLDS = np.round(np.arange(0.5, 0.951, 0.05), 2)


@dataclass
class TruthInstance:
    class_id: int
    mask: np.ndarray
    visible_share: float


@dataclass
class ImageRecord:
    truth: list[TruthInstance]
    ignored: list[np.ndarray]
    predictions: list[Instance]
    ious: np.ndarray = field(default=None)  # (predictions, truth)
    ignored_ious: np.ndarray = field(default=None)  # (predictions, ignored)


def mask_ious(a: Sequence[np.ndarray], b: Sequence[np.ndarray]) -> np.ndarray:
    if not a or not b:
        return np.zeros((len(a), len(b)))
    A = np.stack([m.ravel() for m in a]).astype(np.float32)
    B = np.stack([m.ravel() for m in b]).astype(np.float32)
    inter = A @ B.T
    union = A.sum(1)[:, None] + B.sum(1)[None, :] - inter
    return inter / np.maximum(union, 1.0)


def truth_of(instances: np.ndarray, class_of: Sequence[int], silhouettes: np.ndarray):
    truth, ignored = [], []
    for label in np.unique(instances):
        if label == 0:
            continue
        mask = instances == label
        fid = int(label) - 1
        if mask.sum() < MIN_PIXELS:
            ignored.append(mask)
            continue
        share = float(mask.sum() / max(silhouettes[fid], 1))
        truth.append(TruthInstance(class_of[fid], mask, min(share, 1.0)))
    return truth, ignored


def average_precision(records: Sequence[ImageRecord], class_id: int, threshold: float) -> float | None:
    """COCO-style AP of one class at one IoU threshold; None where the class has no truth."""
    n_truth = sum(sum(t.class_id == class_id for t in r.truth) for r in records)
    if n_truth == 0:
        return None
    scored = []  # (score, is_true_positive) in the order of matching
    for r in records:
        order = sorted(
            (i for i, p in enumerate(r.predictions) if p.class_id == class_id), key=lambda i: -r.predictions[i].score
        )
        taken = set()
        for i in order:
            best, best_j = threshold, -1
            for j, t in enumerate(r.truth):
                if t.class_id == class_id and j not in taken and r.ious[i, j] >= best:
                    best, best_j = r.ious[i, j], j
            if best_j >= 0:
                taken.add(best_j)
                scored.append((r.predictions[i].score, True))
            elif r.ignored_ious.shape[1] and r.ignored_ious[i].max() >= threshold:
                continue  # a sliver the labels leave out: neither right nor wrong
            else:
                scored.append((r.predictions[i].score, False))
    if not scored:
        return 0.0
    scored.sort(key=lambda s: -s[0])
    tp = np.cumsum([s[1] for s in scored])
    fp = np.cumsum([not s[1] for s in scored])
    recall = tp / n_truth
    precision = tp / (tp + fp)
    precision = np.maximum.accumulate(precision[::-1])[::-1]  # the envelope
    points = np.linspace(0, 1, 101)
    idx = np.searchsorted(recall, points, side="left")
    return float(np.mean([precision[i] if i < len(precision) else 0.0 for i in idx]))


def summarise(records: Sequence[ImageRecord], n_classes: int) -> dict:
    ap = {}
    for c in range(n_classes):
        per_t = [average_precision(records, c, t) for t in IOU_THRESHOLDS]
        if per_t[0] is not None:
            ap[c] = per_t
    best_ious = []
    for r in records:
        for j, t in enumerate(r.truth):
            if t.visible_share >= VISIBLE_SHARE:
                best_ious.append(float(r.ious[:, j].max()) if len(r.predictions) else 0.0)
    best_ious = np.array(best_ious)
    return {
        "mask_map50": float(np.mean([v[0] for v in ap.values()])) if ap else 0.0,
        "mask_map50_95": float(np.mean([np.mean(v) for v in ap.values()])) if ap else 0.0,
        "ap50_per_class": {int(c): round(v[0], 4) for c, v in ap.items()},
        "median_iou": float(np.median(best_ious)) if best_ious.size else 0.0,
        "share_visible_iou80": float(np.mean(best_ious >= 0.8)) if best_ious.size else 0.0,
        "visible_instances": int(best_ious.size),
        "truth_instances": int(sum(len(r.truth) for r in records)),
    }, best_ious


def evaluate(segmenter: Segmenter, images: int, seed: int, out: Path | None = None, realism: str = "nominal") -> dict:
    if seed + images >= TRAINING_SEED_START:
        raise ValueError(f"evaluation seeds must stay below {TRAINING_SEED_START} (the training data's)")
    records, latencies, shown = [], [], []
    for sample in tqdm(samples(images, seed, realism=realism), total=images, desc="eval-segmentation", file=sys.stderr):
        silhouettes = sample.world.silhouette_areas("top_view")
        truth, ignored = truth_of(sample.instances, sample.class_of, silhouettes)
        bgr = np.ascontiguousarray(sample.rgb[..., ::-1])
        t0 = time.perf_counter()
        predictions = segmenter.segment(bgr, sample.region)
        latencies.append((time.perf_counter() - t0) * 1e3)
        pm = [p.mask for p in predictions]
        records.append(
            ImageRecord(truth, ignored, predictions, mask_ious(pm, [t.mask for t in truth]), mask_ious(pm, ignored))
        )
        if out is not None and len(shown) < 4 and sample.view == "crate":
            shown.append(draw_instances(bgr, predictions, segmenter.class_names))
    summary, best_ious = summarise(records, len(segmenter.class_names))
    summary["ap50_per_class"] = {segmenter.class_names[c]: v for c, v in summary["ap50_per_class"].items()}
    result = {
        "images": images,
        "seed": seed,
        **summary,
        "latency_ms": float(np.mean(latencies)),
        "latency_p50_ms": float(np.median(latencies)),
        **provenance(realism),
    }
    if out is not None:
        write_report(out, result, best_ious, shown)
    return result


def write_report(out: Path, result: dict, best_ious: np.ndarray, shown: list[np.ndarray]):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out.mkdir(parents=True, exist_ok=True)
    (out / "eval_segmentation.json").write_text(json.dumps(result, indent=1) + "\n")
    fig, ax = plt.subplots(figsize=(6, 3.5))
    ax.hist(best_ious, bins=np.linspace(0, 1, 41), color="tab:green")
    ax.axvline(0.8, color="k", ls="--", lw=1)
    ax.set_xlabel(f"instance mask IoU (fruit >= {int(VISIBLE_SHARE * 100)}% visible)")
    ax.set_ylabel("instances")
    ax.set_title(
        f"median {result['median_iou']:.3f}, >=0.8: {result['share_visible_iou80']:.1%}, "
        f"mAP50 {result['mask_map50']:.3f}"
    )
    fig.tight_layout()
    fig.savefig(out / "iou_histogram.png", dpi=100)
    plt.close(fig)
    if shown:
        while len(shown) < 4:
            shown.append(np.zeros_like(shown[0]))
        grid = np.vstack([np.hstack(shown[:2]), np.hstack(shown[2:4])])
        cv2.imwrite(str(out / "examples.png"), cv2.resize(grid, None, fx=0.5, fy=0.5, interpolation=cv2.INTER_AREA))
