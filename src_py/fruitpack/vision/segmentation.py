"""YOLOv8-seg inference pieces shared by the ONNX Runtime and ultralytics back ends: letterbox
preprocessing and decoding of the exported model's two outputs into instances.

Output layout of an exported YOLOv8/11-seg model (../shared/reference/facts.md, section 9):
output0 (1, 4 + nc + 32, N): box cx, cy, w, h in input pixels, nc class scores (already
sigmoid), 32 mask coefficients, no NMS; output1 (1, 32, H/4, W/4): mask prototypes. A mask is
sigmoid(coefficients . prototypes), cropped to its box, resized to the input, thresholded."""

from __future__ import annotations

from dataclasses import dataclass
from typing import List, Tuple

import cv2
import numpy as np


@dataclass
class Letterbox:
    scale: float
    pad: Tuple[int, int]  # left, top (input pixels)
    input_hw: Tuple[int, int]
    original_hw: Tuple[int, int]


@dataclass
class Instance:
    class_id: int
    score: float
    box: np.ndarray  # x0, y0, x1, y1 in the original image's pixels
    mask: np.ndarray  # bool (H, W) of the original image


def letterbox(image: np.ndarray, size: int) -> Tuple[np.ndarray, Letterbox]:
    """Resize keeping the aspect ratio and pad to size x size with grey (114), as ultralytics does."""
    h, w = image.shape[:2]
    scale = min(size / h, size / w)
    nh, nw = int(round(h * scale)), int(round(w * scale))
    top, left = (size - nh) // 2, (size - nw) // 2
    out = np.full((size, size, 3), 114, np.uint8)
    out[top:top + nh, left:left + nw] = cv2.resize(image, (nw, nh), interpolation=cv2.INTER_LINEAR)
    return out, Letterbox(scale, (left, top), (size, size), (h, w))


def to_input_tensor(letterboxed_rgb: np.ndarray) -> np.ndarray:
    """(1, 3, H, W) float32 in [0, 1], RGB."""
    return np.ascontiguousarray(letterboxed_rgb.transpose(2, 0, 1)[None].astype(np.float32) / 255.0)


def nms(boxes: np.ndarray, scores: np.ndarray, iou_threshold: float) -> List[int]:
    """Greedy non-maximum suppression on x0, y0, x1, y1 boxes; indices kept, best first."""
    order = np.argsort(-scores)
    keep = []
    areas = np.prod(np.clip(boxes[:, 2:] - boxes[:, :2], 0, None), axis=1)
    while order.size:
        i = order[0]
        keep.append(int(i))
        xy0 = np.maximum(boxes[i, :2], boxes[order[1:], :2])
        xy1 = np.minimum(boxes[i, 2:], boxes[order[1:], 2:])
        inter = np.prod(np.clip(xy1 - xy0, 0, None), axis=1)
        iou = inter / (areas[i] + areas[order[1:]] - inter + 1e-12)
        order = order[1:][iou <= iou_threshold]
    return keep


def decode(output0: np.ndarray, output1: np.ndarray, lb: Letterbox, score_threshold: float,
           iou_threshold: float, mask_threshold: float = 0.5, max_instances: int = 100) -> List[Instance]:
    if output0.ndim != 3 or output1.ndim != 4 or output0.shape[0] != 1 or output1.shape[0] != 1:
        raise ValueError(f"unexpected output shapes {output0.shape}, {output1.shape}")
    nm = output1.shape[1]
    pred = output0[0].T  # (N, 4 + nc + nm)
    nc = pred.shape[1] - 4 - nm
    if nc < 1:
        raise ValueError("output0 has no class scores")
    scores_all = pred[:, 4:4 + nc]
    cls = np.argmax(scores_all, axis=1)
    score = scores_all[np.arange(len(pred)), cls]
    sel = score >= score_threshold
    if not np.any(sel):
        return []
    pred, cls, score = pred[sel], cls[sel], score[sel]
    cx, cy, bw, bh = pred[:, 0], pred[:, 1], pred[:, 2], pred[:, 3]
    boxes_in = np.column_stack([cx - bw / 2, cy - bh / 2, cx + bw / 2, cy + bh / 2])
    keep = nms(boxes_in, score, iou_threshold)[:max_instances]
    protos = output1[0]  # (nm, mh, mw)
    mh, mw = protos.shape[1:]
    ih, iw = lb.input_hw
    oh, ow = lb.original_hw
    left, top = lb.pad
    out = []
    for i in keep:
        m = 1.0 / (1.0 + np.exp(-(pred[i, 4 + nc:] @ protos.reshape(nm, -1)).reshape(mh, mw)))
        m = cv2.resize(m.astype(np.float32), (iw, ih), interpolation=cv2.INTER_LINEAR)
        x0, y0, x1, y1 = boxes_in[i]
        crop = np.zeros_like(m, dtype=bool)
        crop[max(int(np.floor(y0)), 0):max(int(np.ceil(y1)), 0), max(int(np.floor(x0)), 0):max(int(np.ceil(x1)), 0)] = True
        m = (m > mask_threshold) & crop
        # Undo the letterbox: cut the padding, scale back to the original image.
        m = m[top:top + int(round(oh * lb.scale)), left:left + int(round(ow * lb.scale))]
        m = cv2.resize(m.astype(np.uint8), (ow, oh), interpolation=cv2.INTER_NEAREST).astype(bool)
        box = (boxes_in[i] - [left, top, left, top]) / lb.scale
        box = np.clip(box, 0, [ow, oh, ow, oh])
        out.append(Instance(int(cls[i]), float(score[i]), box, m))
    return out
