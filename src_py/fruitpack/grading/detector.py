"""The defect detector at run time: models/defect_net.onnx through ONNX Runtime on the crops of
grading.crops, batched over a fruit's views; and the fruit's grade from what it saw
(grading.skin_map, grading.standard)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from fruitpack import paths
from fruitpack.grading.crops import crop_box, detector_input, paste_classes
from fruitpack.grading.settings import GradingSettings
from fruitpack.grading.skin_map import CLASSES, SkinMap
from fruitpack.grading.standard import GradingStandard

MODEL_PATH = paths.MODELS_DIR / "defect_net.onnx"


@dataclass
class View:
    """One look at a fruit: its colour image, the camera, and where the fruit and hand were."""

    rgb: np.ndarray  # (H, W, 3) uint8
    K: np.ndarray  # 3x3
    T_world_cam: np.ndarray  # 4x4 optical frame
    centre: np.ndarray  # the fruit's centre, world
    R_world_hand: np.ndarray  # the hand's rotation the skin map is kept in


@dataclass
class GradeResult:
    grade: str
    defects: list
    coverage: float  # share of the skin any view saw
    best_side: np.ndarray  # hand frame
    skin_map: SkinMap


def training_priors(model: Path) -> tuple[float, np.ndarray]:
    """(boost, class weights) the model was trained with, from its training record beside it:
    the defect shares' boost of its data and the loss's per-class weights (a record from before
    the weights were kept: the training's rule, 1/sqrt(pixel share) over the mean, on its data)."""
    import json

    record = Path(model).with_name("defect_net_training.json")
    if not record.exists():
        raise FileNotFoundError(f"{record} not found: the prior correction needs the model's training record")
    r = json.loads(record.read_text())
    if "class_weights" in r:
        weights = np.asarray(r["class_weights"], float)
    else:
        share = np.asarray(r["data"]["pixels_per_class"], float)
        weights = 1.0 / np.sqrt(np.maximum(share / share.sum(), 1e-4))
        weights /= weights.mean()
    return float(r["data"]["boost"]), weights


class DefectDetector:
    def __init__(self, settings: GradingSettings, model: Path = MODEL_PATH, threads: int = 1):
        import onnxruntime as ort

        self.settings = settings
        opts = ort.SessionOptions()
        opts.intra_op_num_threads = threads
        self.session = ort.InferenceSession(str(paths.require(Path(model))), opts, providers=["CPUExecutionProvider"])
        # Bayes' rule for the priors the training shifted: a class weighted w in the loss learns
        # logits log w too high, and the defect classes log(boost) more (their shares were
        # boosted); both come off, so the argmax is the field's.
        self.logit_offset = np.zeros(len(CLASSES), np.float32)
        if settings.prior_correction:
            boost, weights = training_priors(Path(model))
            self.logit_offset[:] = -np.log(weights)
            self.logit_offset[2:] -= np.log(boost)

    def classes(self, views: list[View], radius: float) -> list[np.ndarray | None]:
        """Per-pixel classes (grading.skin_map.CLASSES) of each view's full image, the fruit's
        crop classified in one batch (None for a view the fruit is behind)."""
        boxes = [crop_box(v.K, v.T_world_cam, v.centre, radius) for v in views]
        batch = [detector_input(v.rgb, b) for v, b in zip(views, boxes) if b is not None]
        if not batch:
            return [None] * len(views)
        logits = self.session.run(None, {"crops": np.stack(batch).astype(np.float32)})[0]
        pred = iter((logits + self.logit_offset[None, :, None, None]).argmax(axis=1))
        return [None if b is None else paste_classes(next(pred), b, v.rgb.shape) for v, b in zip(views, boxes)]

    def grade(self, views: list[View], radius: float, standard: GradingStandard) -> GradeResult:
        from fruitpack.grading.standard import best_side

        skin = SkinMap(radius, self.settings.skin_cells)
        for v, cls in zip(views, self.classes(views, radius)):
            if cls is not None:
                skin.add_view(cls, v.K, v.T_world_cam, v.centre, v.R_world_hand)
        defects = skin.defects(min_cells=self.settings.min_defect_cells)
        side, _ = best_side(defects, radius)
        return GradeResult(standard.grade(defects), defects, skin.coverage(), side, skin)
