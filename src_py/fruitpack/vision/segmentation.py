"""YOLOv8-seg inference pieces shared by the ONNX Runtime and ultralytics back ends: letterbox
preprocessing and decoding of the exported model's two outputs into instances.

Output layout of an exported YOLOv8/11-seg model (../shared/reference/facts.md, section 9):
output0 (1, 4 + nc + 32, N): box cx, cy, w, h in input pixels, nc class scores (already
sigmoid), 32 mask coefficients, no NMS; output1 (1, 32, H/4, W/4): mask prototypes. A mask is
sigmoid(coefficients . prototypes), cropped to its box, resized to the input, thresholded."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np


@dataclass
class Letterbox:
    scale: float
    pad: tuple[int, int]  # left, top (input pixels)
    input_hw: tuple[int, int]
    original_hw: tuple[int, int]


@dataclass
class Instance:
    class_id: int
    score: float
    box: np.ndarray  # x0, y0, x1, y1 in the original image's pixels
    mask: np.ndarray  # bool (H, W) of the original image


def letterbox(image: np.ndarray, size: int) -> tuple[np.ndarray, Letterbox]:
    """Resize keeping the aspect ratio and pad to size x size with grey (114), as ultralytics does."""
    h, w = image.shape[:2]
    scale = min(size / h, size / w)
    nh, nw = int(round(h * scale)), int(round(w * scale))
    top, left = (size - nh) // 2, (size - nw) // 2
    out = np.full((size, size, 3), 114, np.uint8)
    out[top : top + nh, left : left + nw] = cv2.resize(image, (nw, nh), interpolation=cv2.INTER_LINEAR)
    return out, Letterbox(scale, (left, top), (size, size), (h, w))


def to_input_tensor(letterboxed_rgb: np.ndarray) -> np.ndarray:
    """(1, 3, H, W) float32 in [0, 1], RGB."""
    return np.ascontiguousarray(letterboxed_rgb.transpose(2, 0, 1)[None].astype(np.float32) / 255.0)


def nms(boxes: np.ndarray, scores: np.ndarray, iou_threshold: float) -> list[int]:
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


def decode(
    output0: np.ndarray,
    output1: np.ndarray,
    lb: Letterbox,
    score_threshold: float,
    iou_threshold: float,
    mask_threshold: float = 0.5,
    max_instances: int = 100,
) -> list[Instance]:
    """Instances best first. Each mask is computed at the original image's resolution: the
    prototype logits are warped (bilinear) straight from prototype pixels to original pixels
    inside the instance's box, then thresholded, which keeps outlines smooth where the model
    runs at a fraction of the camera's resolution."""
    if output0.ndim != 3 or output1.ndim != 4 or output0.shape[0] != 1 or output1.shape[0] != 1:
        raise ValueError(f"unexpected output shapes {output0.shape}, {output1.shape}")
    nm = output1.shape[1]
    pred = output0[0].T  # (N, 4 + nc + nm)
    nc = pred.shape[1] - 4 - nm
    if nc < 1:
        raise ValueError("output0 has no class scores")
    scores_all = pred[:, 4 : 4 + nc]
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
    logits = (pred[keep, 4 + nc :] @ protos.reshape(nm, -1)).reshape(len(keep), mh, mw).astype(np.float32)
    # Original pixel centre u -> input x = u * scale + left -> prototype x = x * mw / iw (centres).
    sx, sy = lb.scale * mw / iw, lb.scale * mh / ih
    mask_logit = float(np.log(mask_threshold / (1.0 - mask_threshold)))
    out = []
    for k, i in enumerate(keep):
        box = np.clip((boxes_in[i] - [left, top, left, top]) / lb.scale, 0, [ow, oh, ow, oh])
        x0, y0 = int(np.floor(box[0])), int(np.floor(box[1]))
        x1, y1 = int(np.ceil(box[2])), int(np.ceil(box[3]))
        mask = np.zeros((oh, ow), bool)
        if x1 > x0 and y1 > y0:
            M = np.array(
                [[sx, 0.0, (x0 + 0.5) * sx + left * mw / iw - 0.5], [0.0, sy, (y0 + 0.5) * sy + top * mh / ih - 0.5]],
                np.float32,
            )
            crop = cv2.warpAffine(
                logits[k],
                M,
                (x1 - x0, y1 - y0),
                flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP,
                borderMode=cv2.BORDER_REPLICATE,
            )
            mask[y0:y1, x0:x1] = crop > mask_logit
        out.append(Instance(int(cls[i]), float(score[i]), box, mask))
    return out


def instance_image(instances: Sequence[Instance], shape: tuple[int, int]) -> np.ndarray:
    """One mono image of instance ids (1 = best instance, 0 = background); where masks overlap
    the better-scored instance wins. Ids above 255 do not fit mono8 and are left out."""
    ids = np.zeros(shape, np.uint8)
    for k in range(min(len(instances), 255), 0, -1):
        ids[instances[k - 1].mask] = k
    return ids


def check_image(image) -> np.ndarray:
    """The image as (H, W, 3) uint8, or ValueError saying what is wrong with it."""
    if not isinstance(image, np.ndarray):
        raise ValueError("image is not an array")
    if image.ndim != 3 or image.shape[2] != 3:
        raise ValueError(f"image must be H x W x 3 colour, got shape {image.shape}")
    if image.shape[0] == 0 or image.shape[1] == 0:
        raise ValueError("image has zero size")
    if image.dtype != np.uint8:
        raise ValueError(f"image must be 8-bit, got {image.dtype}")
    return image


class Segmenter:
    """Instance segmentation of a colour image into fruit instances (class ids index
    `class_names`, the fruit kinds). Back ends share preprocessing and decoding."""

    class_names: list[str]

    def __init__(self, score_threshold: float, iou_threshold: float):
        self.score_threshold = score_threshold
        self.iou_threshold = iou_threshold

    def segment(self, bgr: np.ndarray, region: Sequence[float] | None = None) -> list[Instance]:
        """Instances best first. With a region (x0, y0, x1, y1; `vision.roi.work_region`), only
        that part of the image is segmented, at the model's full input size; masks and boxes
        still come in the whole image's pixels."""
        image = check_image(bgr)
        if region is None:
            return self._segment(image)
        from fruitpack.vision.roi import check_region

        h, w = image.shape[:2]
        x0, y0, x1, y1 = check_region(region, w, h)
        found = self._segment(np.ascontiguousarray(image[y0:y1, x0:x1]))
        for inst in found:
            mask = np.zeros((h, w), bool)
            mask[y0:y1, x0:x1] = inst.mask
            inst.mask = mask
            inst.box = np.asarray(inst.box, float) + [x0, y0, x0, y0]
        return found

    def _segment(self, bgr: np.ndarray) -> list[Instance]:
        raise NotImplementedError


class OnnxSegmenter(Segmenter):
    """An exported YOLOv8-seg model through ONNX Runtime (CPU, or CUDA where installed)."""

    def __init__(
        self,
        model_path: Path,
        class_names: Sequence[str],
        score_threshold: float,
        iou_threshold: float,
        threads: int = 0,
    ):
        super().__init__(score_threshold, iou_threshold)
        import onnxruntime as ort

        if not Path(model_path).exists():
            raise FileNotFoundError(f"segmentation model {model_path} not found")
        options = ort.SessionOptions()
        if threads:
            options.intra_op_num_threads = threads
        providers = [p for p in ("CUDAExecutionProvider", "CPUExecutionProvider") if p in ort.get_available_providers()]
        self.session = ort.InferenceSession(str(model_path), options, providers=providers)
        inp = self.session.get_inputs()[0]
        self.input_name = inp.name
        self.input_size = int(inp.shape[2])
        self.class_names = list(class_names)
        nc = int(self.session.get_outputs()[0].shape[1]) - 4 - int(self.session.get_outputs()[1].shape[1])
        if nc != len(self.class_names):
            raise ValueError(f"{model_path} has {nc} classes, expected {len(self.class_names)} ({self.class_names})")

    def _segment(self, bgr: np.ndarray) -> list[Instance]:
        boxed, lb = letterbox(bgr[..., ::-1], self.input_size)
        out0, out1 = self.session.run(None, {self.input_name: to_input_tensor(boxed)})
        return decode(out0, out1, lb, self.score_threshold, self.iou_threshold)


def class_map(model_names: dict[int, str], wanted: Sequence[str]) -> dict[int, int]:
    """Model class index -> index into `wanted`, by name (a COCO model's apple, orange and
    banana map to ours; its other classes are dropped)."""
    lower = [w.lower() for w in wanted]
    return {int(i): lower.index(n.lower()) for i, n in model_names.items() if n.lower() in lower}


class UltralyticsSegmenter(Segmenter):
    """A `.pt` model through ultralytics, where ultralytics is installed (e.g. a GPU machine
    with COCO weights); classes are picked by name."""

    def __init__(
        self,
        model_path: Path,
        class_names: Sequence[str],
        score_threshold: float,
        iou_threshold: float,
        imgsz: int | None = None,
    ):
        super().__init__(score_threshold, iou_threshold)
        try:
            from ultralytics import YOLO
        except ImportError as err:
            raise RuntimeError("backend 'ultralytics' needs the ultralytics package in this Python") from err
        self.model = YOLO(str(model_path), task="segment")
        self.class_names = list(class_names)
        self.mapping = class_map(self.model.names, self.class_names)
        if not self.mapping:
            raise ValueError(f"{model_path} has none of the classes {self.class_names}")
        self.imgsz = imgsz or int(self.model.overrides.get("imgsz", 640))

    def _segment(self, bgr: np.ndarray) -> list[Instance]:
        result = self.model.predict(
            bgr,
            imgsz=self.imgsz,
            conf=self.score_threshold,
            iou=self.iou_threshold,
            classes=sorted(self.mapping),
            retina_masks=True,
            verbose=False,
        )[0]
        if result.masks is None:
            return []
        masks = result.masks.data.cpu().numpy() > 0.5
        boxes = result.boxes.xyxy.cpu().numpy()
        out = [
            Instance(self.mapping[int(c)], float(s), b, m)
            for c, s, b, m in zip(result.boxes.cls.cpu().numpy(), result.boxes.conf.cpu().numpy(), boxes, masks)
        ]
        return sorted(out, key=lambda i: -i.score)


BACKENDS = {"onnx": OnnxSegmenter, "ultralytics": UltralyticsSegmenter}
DEFAULT_MODEL = {"onnx": "fruit_seg.onnx", "ultralytics": "fruit_seg.pt"}


def make_segmenter(
    backend: str = "onnx",
    model_path: Path | None = None,
    score_threshold: float | None = None,
    iou_threshold: float | None = None,
    **kwargs,
) -> Segmenter:
    """The segmenter of a back end with the shipped model and, where not given, the thresholds of
    segmentation_thresholds()."""
    from fruitpack import paths
    from fruitpack.workcell import FRUIT_KINDS

    if backend not in BACKENDS:
        raise ValueError(f"unknown segmentation backend '{backend}'; known: {', '.join(BACKENDS)}")
    defaults = segmentation_thresholds() if score_threshold is None or iou_threshold is None else {}
    model_path = Path(model_path) if model_path else paths.MODELS_DIR / DEFAULT_MODEL[backend]
    return BACKENDS[backend](
        model_path,
        FRUIT_KINDS,
        defaults["score_threshold"] if score_threshold is None else score_threshold,
        defaults["iou_threshold"] if iou_threshold is None else iou_threshold,
        **kwargs,
    )


def segmentation_thresholds(config: dict | None = None) -> dict:
    """fruitpack.yaml's perception thresholds as make_segmenter's keywords (config: its mapping,
    a node's from the parameter server; default the file's)."""
    if config is None:
        from fruitpack.config import load_config

        config = load_config()
    p = config["perception"]
    return {"score_threshold": float(p["segmentation_threshold"]), "iou_threshold": float(p["iou_threshold"])}


def draw_instances(
    bgr: np.ndarray, instances: Sequence[Instance], class_names: Sequence[str], alpha: float = 0.45
) -> np.ndarray:
    """Debug image: each mask tinted in its own colour with its outline, class and score."""
    out = bgr.copy()
    rng = np.random.default_rng(7)
    colours = rng.integers(60, 255, size=(max(len(instances), 1), 3))
    for inst, colour in zip(instances, colours):
        c = tuple(int(v) for v in colour)
        out[inst.mask] = (out[inst.mask] * (1 - alpha) + np.array(c) * alpha).astype(np.uint8)
        contours, _ = cv2.findContours(inst.mask.astype(np.uint8), cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)
        cv2.drawContours(out, contours, -1, c, 1)
        x0, y0 = int(inst.box[0]), int(inst.box[1])
        cv2.putText(
            out,
            f"{class_names[inst.class_id]} {inst.score:.2f}",
            (x0, max(y0 - 3, 10)),
            cv2.FONT_HERSHEY_SIMPLEX,
            0.4,
            c,
            1,
            cv2.LINE_AA,
        )
    return out
